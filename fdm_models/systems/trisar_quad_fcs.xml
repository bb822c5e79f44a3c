<?xml version="1.0"?>
<!--
  Inner loops of the TriSAR quadcopter, run by JSBSim at the physics rate:
  attitude (P on Euler roll/pitch error) -> body rates (P on rate error, scaled by inertia)
  -> moments -> quad-X mixer -> per-motor thrust clip -> first-order motor lag.

  Inputs written by the Python autopilot (trisar_fleet.vehicle.fdm):
    fcs/armed                0 or 1; 0 stops every motor
    fcs/roll-cmd-rad         Euler roll setpoint (NED body, right wing down positive)
    fcs/pitch-cmd-rad        Euler pitch setpoint (nose up positive)
    fcs/yaw-rate-cmd-rad_sec body yaw-rate setpoint (nose right positive)
    fcs/thrust-cmd-n         collective thrust setpoint, newtons
  Gains are properties (fcs/gain/...) so the autopilot's parameter table can override them.
  Motor order and spin: 1 FR CCW, 2 RL CCW, 3 FL CW, 4 RR CW (ArduCopter quad X).
-->
<system name="trisar_quad_fcs">

  <property value="0"> fcs/armed </property>
  <property value="0"> fcs/roll-cmd-rad </property>
  <property value="0"> fcs/pitch-cmd-rad </property>
  <property value="0"> fcs/yaw-rate-cmd-rad_sec </property>
  <property value="0"> fcs/thrust-cmd-n </property>
  <property value="7.0"> fcs/gain/att-kp </property>
  <property value="0.30"> fcs/gain/rate-rp-kp </property>
  <property value="0.12"> fcs/gain/rate-y-kp </property>
  <property value="8.0"> fcs/gain/motor-max-n </property>
  <property value="0.016"> fcs/gain/km-m </property>

  <channel name="attitude">
    <fcs_function name="fcs/p-cmd-rad_sec">
      <function>
        <product>
          <property> fcs/gain/att-kp </property>
          <difference> <property> fcs/roll-cmd-rad </property> <property> attitude/phi-rad </property> </difference>
        </product>
      </function>
      <clipto> <min> -3.5 </min> <max> 3.5 </max> </clipto>
    </fcs_function>
    <fcs_function name="fcs/q-cmd-rad_sec">
      <function>
        <product>
          <property> fcs/gain/att-kp </property>
          <difference> <property> fcs/pitch-cmd-rad </property> <property> attitude/theta-rad </property> </difference>
        </product>
      </function>
      <clipto> <min> -3.5 </min> <max> 3.5 </max> </clipto>
    </fcs_function>
  </channel>

  <channel name="rate">
    <fcs_function name="fcs/roll-moment-nm">
      <function>
        <product>
          <property> fcs/gain/rate-rp-kp </property>
          <difference> <property> fcs/p-cmd-rad_sec </property> <property> velocities/p-rad_sec </property> </difference>
        </product>
      </function>
      <clipto> <min> -1.2 </min> <max> 1.2 </max> </clipto>
    </fcs_function>
    <fcs_function name="fcs/pitch-moment-nm">
      <function>
        <product>
          <property> fcs/gain/rate-rp-kp </property>
          <difference> <property> fcs/q-cmd-rad_sec </property> <property> velocities/q-rad_sec </property> </difference>
        </product>
      </function>
      <clipto> <min> -1.2 </min> <max> 1.2 </max> </clipto>
    </fcs_function>
    <fcs_function name="fcs/yaw-moment-cmd-nm">
      <function>
        <product>
          <property> fcs/gain/rate-y-kp </property>
          <difference> <property> fcs/yaw-rate-cmd-rad_sec </property> <property> velocities/r-rad_sec </property> </difference>
        </product>
      </function>
      <clipto> <min> -0.15 </min> <max> 0.15 </max> </clipto>
    </fcs_function>
  </channel>

  <channel name="mixer">
    <!-- T_i = T/4 + (sx_i * M - sy_i * L) / (4 a) + s_i * N / (4 km), a = 0.159 m. -->
    <fcs_function name="fcs/motor1-cmd-n">
      <function>
        <product>
          <property> fcs/armed </property>
          <sum>
            <product> <value> 0.25 </value> <property> fcs/thrust-cmd-n </property> </product>
            <product> <value> -1.5723 </value> <property> fcs/roll-moment-nm </property> </product>
            <product> <value> 1.5723 </value> <property> fcs/pitch-moment-nm </property> </product>
            <quotient> <product> <value> 0.25 </value> <property> fcs/yaw-moment-cmd-nm </property> </product> <property> fcs/gain/km-m </property> </quotient>
          </sum>
        </product>
      </function>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </fcs_function>
    <fcs_function name="fcs/motor2-cmd-n">
      <function>
        <product>
          <property> fcs/armed </property>
          <sum>
            <product> <value> 0.25 </value> <property> fcs/thrust-cmd-n </property> </product>
            <product> <value> 1.5723 </value> <property> fcs/roll-moment-nm </property> </product>
            <product> <value> -1.5723 </value> <property> fcs/pitch-moment-nm </property> </product>
            <quotient> <product> <value> 0.25 </value> <property> fcs/yaw-moment-cmd-nm </property> </product> <property> fcs/gain/km-m </property> </quotient>
          </sum>
        </product>
      </function>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </fcs_function>
    <fcs_function name="fcs/motor3-cmd-n">
      <function>
        <product>
          <property> fcs/armed </property>
          <sum>
            <product> <value> 0.25 </value> <property> fcs/thrust-cmd-n </property> </product>
            <product> <value> 1.5723 </value> <property> fcs/roll-moment-nm </property> </product>
            <product> <value> 1.5723 </value> <property> fcs/pitch-moment-nm </property> </product>
            <quotient> <product> <value> -0.25 </value> <property> fcs/yaw-moment-cmd-nm </property> </product> <property> fcs/gain/km-m </property> </quotient>
          </sum>
        </product>
      </function>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </fcs_function>
    <fcs_function name="fcs/motor4-cmd-n">
      <function>
        <product>
          <property> fcs/armed </property>
          <sum>
            <product> <value> 0.25 </value> <property> fcs/thrust-cmd-n </property> </product>
            <product> <value> -1.5723 </value> <property> fcs/roll-moment-nm </property> </product>
            <product> <value> -1.5723 </value> <property> fcs/pitch-moment-nm </property> </product>
            <quotient> <product> <value> -0.25 </value> <property> fcs/yaw-moment-cmd-nm </property> </product> <property> fcs/gain/km-m </property> </quotient>
          </sum>
        </product>
      </function>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </fcs_function>
  </channel>

  <channel name="motors">
    <!-- First-order motor and prop spin-up lag, time constant 40 ms. -->
    <lag_filter name="fcs/motor1-thrust-n"> <input> fcs/motor1-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <lag_filter name="fcs/motor2-thrust-n"> <input> fcs/motor2-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <lag_filter name="fcs/motor3-thrust-n"> <input> fcs/motor3-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <lag_filter name="fcs/motor4-thrust-n"> <input> fcs/motor4-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <fcs_function name="fcs/yaw-moment-nm">
      <function>
        <product>
          <property> fcs/gain/km-m </property>
          <difference>
            <sum> <property> fcs/motor1-thrust-n </property> <property> fcs/motor2-thrust-n </property> </sum>
            <sum> <property> fcs/motor3-thrust-n </property> <property> fcs/motor4-thrust-n </property> </sum>
          </difference>
        </product>
      </function>
    </fcs_function>
  </channel>

</system>
