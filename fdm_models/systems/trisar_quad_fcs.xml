<?xml version="1.0"?>
<!--
  Inner loops of the TriSAR quadcopter, run by JSBSim at the physics rate:
  attitude (P on Euler roll/pitch error) -> body rates (P on rate error, scaled by inertia)
  -> moments -> quad-X mixer -> per-motor thrust clip -> first-order motor lag.

  Each loop is written inside the mixer term that uses it, and each term is computed once for
  the four motors: a JSBSim component costs more than the arithmetic it does (docs/scaling.md).
  min(max(x, lo), hi) clips as <clipto> does, and fcs/armed is 0 or 1, so multiplying each term
  by it is exact: the floats are those of one component per loop.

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

  <channel name="inner-loops">
    <!-- T_i = T/4 + (sx_i * M - sy_i * L) / (4 a) + s_i * N / (4 km), a = 0.159 m:
         each term once, then their sum per motor. -->
    <fcs_function name="fcs/mix-thrust-n">
      <function> <product> <property> fcs/armed </property> <value> 0.25 </value> <property> fcs/thrust-cmd-n </property> </product> </function>
    </fcs_function>
    <fcs_function name="fcs/mix-roll-n">
      <!-- L / (4 a): roll moment = rate P on (roll-rate setpoint = attitude P, +-3.5 rad/s), +-1.2 N m -->
      <function>
        <product>
          <property> fcs/armed </property>
          <value> 1.5723 </value>
          <min> <max>
            <product>
              <property> fcs/gain/rate-rp-kp </property>
              <difference>
                <min> <max>
                  <product> <property> fcs/gain/att-kp </property> <difference> <property> fcs/roll-cmd-rad </property> <property> attitude/phi-rad </property> </difference> </product>
                  <value> -3.5 </value> </max> <value> 3.5 </value> </min>
                <property> velocities/p-rad_sec </property>
              </difference>
            </product>
            <value> -1.2 </value> </max> <value> 1.2 </value> </min>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="fcs/mix-pitch-n">
      <!-- M / (4 a): pitch moment = rate P on (pitch-rate setpoint = attitude P, +-3.5 rad/s), +-1.2 N m -->
      <function>
        <product>
          <property> fcs/armed </property>
          <value> 1.5723 </value>
          <min> <max>
            <product>
              <property> fcs/gain/rate-rp-kp </property>
              <difference>
                <min> <max>
                  <product> <property> fcs/gain/att-kp </property> <difference> <property> fcs/pitch-cmd-rad </property> <property> attitude/theta-rad </property> </difference> </product>
                  <value> -3.5 </value> </max> <value> 3.5 </value> </min>
                <property> velocities/q-rad_sec </property>
              </difference>
            </product>
            <value> -1.2 </value> </max> <value> 1.2 </value> </min>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="fcs/mix-yaw-n">
      <!-- N / (4 km): yaw moment = rate P on the yaw-rate setpoint, +-0.15 N m -->
      <function>
        <quotient>
          <product>
            <property> fcs/armed </property>
            <value> 0.25 </value>
            <min> <max>
              <product> <property> fcs/gain/rate-y-kp </property> <difference> <property> fcs/yaw-rate-cmd-rad_sec </property> <property> velocities/r-rad_sec </property> </difference> </product>
              <value> -0.15 </value> </max> <value> 0.15 </value> </min>
          </product>
          <property> fcs/gain/km-m </property>
        </quotient>
      </function>
    </fcs_function>
    <summer name="fcs/motor1-cmd-n">
      <input> fcs/mix-thrust-n </input> <input> -fcs/mix-roll-n </input> <input> fcs/mix-pitch-n </input> <input> fcs/mix-yaw-n </input>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </summer>
    <summer name="fcs/motor2-cmd-n">
      <input> fcs/mix-thrust-n </input> <input> fcs/mix-roll-n </input> <input> -fcs/mix-pitch-n </input> <input> fcs/mix-yaw-n </input>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </summer>
    <summer name="fcs/motor3-cmd-n">
      <input> fcs/mix-thrust-n </input> <input> fcs/mix-roll-n </input> <input> fcs/mix-pitch-n </input> <input> -fcs/mix-yaw-n </input>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </summer>
    <summer name="fcs/motor4-cmd-n">
      <input> fcs/mix-thrust-n </input> <input> -fcs/mix-roll-n </input> <input> -fcs/mix-pitch-n </input> <input> -fcs/mix-yaw-n </input>
      <clipto> <min> 0 </min> <max> fcs/gain/motor-max-n </max> </clipto>
    </summer>
    <!-- First-order motor and prop spin-up lag, time constant 40 ms. -->
    <lag_filter name="fcs/motor1-thrust-n"> <input> fcs/motor1-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <lag_filter name="fcs/motor2-thrust-n"> <input> fcs/motor2-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <lag_filter name="fcs/motor3-thrust-n"> <input> fcs/motor3-cmd-n </input> <c1> 25 </c1> </lag_filter>
    <lag_filter name="fcs/motor4-thrust-n"> <input> fcs/motor4-cmd-n </input> <c1> 25 </c1> </lag_filter>
  </channel>

</system>
