<?xml version="1.0"?>
<!--
  TriSAR quadcopter: an F450-class quad X (1.5 kg all-up, 450 mm motor-to-motor diagonal,
  2212 920 kV motors on 3S with 10x4.5 props, about 8 N static thrust each, T/W about 2.2).

  Rotors are external forces along body -z at the motor positions, driven by the flight-control
  system (systems/trisar_quad_fcs.xml), which runs the attitude and rate loops, the quad-X mixer
  and a first-order motor lag at the physics rate. The yaw reaction torque of the props is an
  external moment about body z. Body drag is isotropic: Cd * S = 0.04 m^2 against the relative
  wind. Motor order and spin follow ArduCopter's quad X: 1 front-right CCW, 2 rear-left CCW,
  3 front-left CW, 4 rear-right CW.

  Structural frame (JSBSim): x aft, y right, z up, origin at the centre of gravity.
-->
<fdm_config name="trisar_quad" version="2.0" release="ALPHA">

  <fileheader>
    <author>TriSAR SITL</author>
    <filecreationdate>2026-12-13</filecreationdate>
    <version>1.0</version>
    <description>F450-class quadcopter X for TriSAR SITL</description>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.04 </wingarea>
    <wingspan unit="M"> 0.45 </wingspan>
    <chord unit="M"> 0.1 </chord>
    <htailarea unit="M2"> 0.0 </htailarea>
    <htailarm unit="M"> 0.0 </htailarm>
    <vtailarea unit="M2"> 0.0 </vtailarea>
    <vtailarm unit="M"> 0.0 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="VRP" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>

  <mass_balance>
    <!-- Lumped F450 figures: frame, 4 motors, ESCs, 3S 3000 mAh pack, flight controller. -->
    <ixx unit="KG*M2"> 0.0123 </ixx>
    <iyy unit="KG*M2"> 0.0123 </iyy>
    <izz unit="KG*M2"> 0.0224 </izz>
    <ixy unit="KG*M2"> 0.0 </ixy>
    <ixz unit="KG*M2"> 0.0 </ixz>
    <iyz unit="KG*M2"> 0.0 </iyz>
    <emptywt unit="KG"> 1.5 </emptywt>
    <location name="CG" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <!-- Four skid feet 0.12 m below the CG; stiff, over-damped, high friction: it sits still. -->
    <contact type="BOGEY" name="FOOT_FR">
      <location unit="M"> <x> -0.12 </x> <y> 0.12 </y> <z> -0.12 </z> </location>
      <static_friction> 0.9 </static_friction>
      <dynamic_friction> 0.7 </dynamic_friction>
      <rolling_friction> 0.7 </rolling_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="FOOT_RL">
      <location unit="M"> <x> 0.12 </x> <y> -0.12 </y> <z> -0.12 </z> </location>
      <static_friction> 0.9 </static_friction>
      <dynamic_friction> 0.7 </dynamic_friction>
      <rolling_friction> 0.7 </rolling_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="FOOT_FL">
      <location unit="M"> <x> -0.12 </x> <y> -0.12 </y> <z> -0.12 </z> </location>
      <static_friction> 0.9 </static_friction>
      <dynamic_friction> 0.7 </dynamic_friction>
      <rolling_friction> 0.7 </rolling_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="FOOT_RR">
      <location unit="M"> <x> 0.12 </x> <y> 0.12 </y> <z> -0.12 </z> </location>
      <static_friction> 0.9 </static_friction>
      <dynamic_friction> 0.7 </dynamic_friction>
      <rolling_friction> 0.7 </rolling_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 60 </damping_coeff>
      <max_steer unit="DEG"> 0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
  </ground_reactions>

  <system file="trisar_quad_fcs"/>

  <external_reactions>
    <!-- Rotor thrusts in lbf along body -z (up), from the motor lag outputs. -->
    <force name="rotor1" frame="BODY">
      <function> <product> <property> fcs/motor1-thrust-n </property> <value> 0.224809 </value> </product> </function>
      <location unit="M"> <x> -0.159 </x> <y> 0.159 </y> <z> 0.0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> -1 </z> </direction>
    </force>
    <force name="rotor2" frame="BODY">
      <function> <product> <property> fcs/motor2-thrust-n </property> <value> 0.224809 </value> </product> </function>
      <location unit="M"> <x> 0.159 </x> <y> -0.159 </y> <z> 0.0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> -1 </z> </direction>
    </force>
    <force name="rotor3" frame="BODY">
      <function> <product> <property> fcs/motor3-thrust-n </property> <value> 0.224809 </value> </product> </function>
      <location unit="M"> <x> -0.159 </x> <y> -0.159 </y> <z> 0.0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> -1 </z> </direction>
    </force>
    <force name="rotor4" frame="BODY">
      <function> <product> <property> fcs/motor4-thrust-n </property> <value> 0.224809 </value> </product> </function>
      <location unit="M"> <x> 0.159 </x> <y> 0.159 </y> <z> 0.0 </z> </location>
      <direction> <x> 0 </x> <y> 0 </y> <z> -1 </z> </direction>
    </force>
    <!-- Prop drag reaction about body z, km ((T1 + T2) - (T3 + T4)) N m in lbf*ft: CCW rotors
         yaw the body right (NED +N). -->
    <moment name="rotor_yaw" frame="BODY">
      <function>
        <product>
          <property> fcs/gain/km-m </property>
          <difference>
            <sum> <property> fcs/motor1-thrust-n </property> <property> fcs/motor2-thrust-n </property> </sum>
            <sum> <property> fcs/motor3-thrust-n </property> <property> fcs/motor4-thrust-n </property> </sum>
          </difference>
          <value> 0.737562 </value>
        </product>
      </function>
      <direction> <x> 0 </x> <y> 0 </y> <z> 1 </z> </direction>
    </moment>
  </external_reactions>

  <aerodynamics>
    <!-- Isotropic body drag against the relative wind; CdS is the wing area above (Cd = 1). -->
    <axis name="DRAG">
      <function name="aero/force/body_drag">
        <description>Body drag</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <value> 1.0 </value>
        </product>
      </function>
    </axis>
    <!-- No aerodynamic moments: declared so the moment axes are explicit (body X, Y, Z). -->
    <axis name="ROLL">
      <function name="aero/moment/roll_none"> <description>None</description> <value> 0.0 </value> </function>
    </axis>
  </aerodynamics>

</fdm_config>
