<?xml version="1.0"?>
<!--
  ftcbed flight-control system of the Aerosonde: actuators and the actuator-fault hooks.

  All faults are applied HERE, inside JSBSim's FCS (nothing is faulted in Python):

    elevator:  ftcbed/elevator-cmd-in-rad       (written by the plant, rad)
             + (fcs/elevator-cmd-norm + fcs/pitch-trim-cmd-norm) * ftcbed/elevator/max-rad
                                                (JSBSim's longitudinal trim adjusts
                                                 fcs/pitch-trim-cmd-norm; the plant moves the
                                                 trimmed value into elevator-cmd-in-rad and
                                                 zeroes the norms, bit-exactly)
           ->  ftcbed/elevator-cmd-rad           (u0, the commanded elevator, rad)
           ->  ftcbed/elevator-faulted-cmd-rad   = effectiveness * u0 + bias        (fault model (4))
                                                   or hardover-dir (+1/-1) while a hardover is set
           ->  actuator fcs/elevator-actuator    (first-order lag 1/tau, rate limit
                                                   rate-max * rate-scale, position clip
                                                   (min..max) * limit-scale;
                                                   malfunction/fail_stuck|fail_hardover|fail_zero)
           ->  fcs/elevator-pos-rad              (the surface the aerodynamics see, same run())

    throttle:  fcs/throttle-cmd-norm  (written by the plant; adjusted by JSBSim's trim)
           ->  ftcbed/throttle-faulted-cmd-norm  = effectiveness * cmd + bias
           ->  actuator fcs/throttle-actuator    (clip 0..1, fail_stuck)
           ->  ftcbed/throttle-applied-norm
           ->  fcs/throttle-pos-norm             = applied * propulsion/thrust-max-lbf
                                                   (the unit motor gives 1 lbf per unit)

    aileron / rudder: while ftcbed/lateral/hold-on is 1 (the plant sets it after the trim), the
             lateral hold's command (systems/ftcbed_lateral.xml, computed in the PREVIOUS run()
             from the state after it), else ftcbed/{aileron,rudder}-cmd-rad (0: the trim)
           ->  ftcbed/{aileron,rudder}-in-rad -> plain actuators -> fcs/{aileron,rudder}-pos-rad

    The Aerosonde's lateral hold gains (the law: systems/ftcbed_lateral.xml): bank 0.2 rad
    aileron per rad, roll damping 0.02 rad per rad/s, heading 1 rad bank per rad up to
    0.35 rad, yaw damper 0.1 rad rudder per rad/s; no bank integral and no command clip (the
    actuators clip). With Cl_da = 0.17 at 25 m/s the roll loop has wn ~ 4.8 rad/s, zeta ~ 1.
-->
<system name="ftcbed_fcs">

  <!-- ================= actuator parameters (single source) ================= -->
  <property value="-0.4363323129985824"> ftcbed/elevator/min-rad </property>   <!-- -25 deg -->
  <property value="0.4363323129985824">  ftcbed/elevator/max-rad </property>   <!-- +25 deg -->
  <property value="3.490658503988659">   ftcbed/elevator/rate-max-rad_sec </property> <!-- 200 deg/s -->
  <property value="0.05">                ftcbed/elevator/tau-sec </property>
  <property value="0.4363323129985824">  ftcbed/aileron/max-rad </property>
  <property value="0.4363323129985824">  ftcbed/rudder/max-rad </property>
  <property value="0.02">                ftcbed/aileron/tau-sec </property>
  <property value="0.02">                ftcbed/rudder/tau-sec </property>

  <!-- ================= fault hooks (written by the plant's apply_faults) ================= -->
  <property value="1.0"> ftcbed/fault/elevator-effectiveness </property>
  <property value="0.0"> ftcbed/fault/elevator-bias-rad </property>
  <property value="1.0"> ftcbed/fault/elevator-rate-scale </property>
  <property value="0.0"> ftcbed/fault/elevator-hardover-dir </property>
  <property value="1.0"> ftcbed/fault/elevator-limit-scale </property>   <!-- reduced position limits -->
  <property value="1.0"> ftcbed/fault/throttle-effectiveness </property>
  <property value="0.0"> ftcbed/fault/throttle-bias </property>

  <!-- ================= inputs written by the plant ================= -->
  <property value="0.0"> ftcbed/elevator-cmd-in-rad </property>
  <property value="0.0"> ftcbed/aileron-cmd-rad </property>
  <property value="0.0"> ftcbed/rudder-cmd-rad </property>

  <!-- ================= the Aerosonde's lateral hold (law: systems/ftcbed_lateral.xml) ====== -->
  <property value="0.0">  ftcbed/lateral/hold-on </property>      <!-- 1: the hold flies -->
  <property value="0.2">  ftcbed/lateral/k-phi </property>        <!-- rad aileron / rad bank -->
  <property value="0.02"> ftcbed/lateral/k-p </property>          <!-- rad aileron / (rad/s) -->
  <property value="1.0">  ftcbed/lateral/k-psi </property>        <!-- rad bank / rad heading -->
  <property value="0.35"> ftcbed/lateral/phi-max-rad </property>
  <property value="-0.35"> ftcbed/lateral/phi-min-rad </property>
  <property value="0.1">  ftcbed/lateral/k-r </property>          <!-- rad rudder / (rad/s) -->
  <property value="0.0">  ftcbed/lateral/ki-kphi </property>      <!-- no bank integral -->
  <property value="1e9">  ftcbed/lateral/max-cmd </property>      <!-- no command clip -->
  <property value="-1e9"> ftcbed/lateral/min-cmd </property>
  <property value="0.0">  ftcbed/lateral/aileron-cmd </property>  <!-- outputs of the hold -->
  <property value="0.0">  ftcbed/lateral/rudder-cmd </property>
  <!-- rotational gust (body axes); the aerodynamics see body rates minus these -->
  <property value="0.0"> ftcbed/gust/p-rad_sec </property>
  <property value="0.0"> ftcbed/gust/q-rad_sec </property>
  <property value="0.0"> ftcbed/gust/r-rad_sec </property>

  <channel name="elevator">
    <fcs_function name="ftcbed/elevator-cmd-rad">
      <function>
        <sum>
          <property>ftcbed/elevator-cmd-in-rad</property>
          <product>
            <sum>
              <property>fcs/elevator-cmd-norm</property>
              <property>fcs/pitch-trim-cmd-norm</property>
            </sum>
            <property>ftcbed/elevator/max-rad</property>
          </product>
        </sum>
      </function>
      <output>ftcbed/elevator-cmd-rad</output>
    </fcs_function>

    <fcs_function name="ftcbed/elevator-faulted-cmd-rad">
      <function>
        <ifthen>
          <nq><property>ftcbed/fault/elevator-hardover-dir</property><value>0.0</value></nq>
          <property>ftcbed/fault/elevator-hardover-dir</property>
          <sum>
            <product>
              <property>ftcbed/fault/elevator-effectiveness</property>
              <property>ftcbed/elevator-cmd-rad</property>
            </product>
            <property>ftcbed/fault/elevator-bias-rad</property>
          </sum>
        </ifthen>
      </function>
      <output>ftcbed/elevator-faulted-cmd-rad</output>
    </fcs_function>

    <fcs_function name="ftcbed/elevator/rate-limit-rad_sec">
      <function>
        <product>
          <property>ftcbed/elevator/rate-max-rad_sec</property>
          <property>ftcbed/fault/elevator-rate-scale</property>
        </product>
      </function>
      <output>ftcbed/elevator/rate-limit-rad_sec</output>
    </fcs_function>

    <!-- JSBSim's actuator <lag> is the coefficient C of C/(s + C), i.e. 1/tau -->
    <fcs_function name="ftcbed/elevator/lag-1_sec">
      <function>
        <quotient><value>1.0</value><property>ftcbed/elevator/tau-sec</property></quotient>
      </function>
      <output>ftcbed/elevator/lag-1_sec</output>
    </fcs_function>

    <!-- reduced position limits: the travel limits x ftcbed/fault/elevator-limit-scale
         (1 = nominal; x 1.0 is exact, so the nominal clip is unchanged) -->
    <fcs_function name="ftcbed/elevator/fault-min-rad">
      <function>
        <product>
          <property>ftcbed/elevator/min-rad</property>
          <property>ftcbed/fault/elevator-limit-scale</property>
        </product>
      </function>
      <output>ftcbed/elevator/fault-min-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/elevator/fault-max-rad">
      <function>
        <product>
          <property>ftcbed/elevator/max-rad</property>
          <property>ftcbed/fault/elevator-limit-scale</property>
        </product>
      </function>
      <output>ftcbed/elevator/fault-max-rad</output>
    </fcs_function>

    <actuator name="fcs/elevator-actuator">
      <input>ftcbed/elevator-faulted-cmd-rad</input>
      <lag>ftcbed/elevator/lag-1_sec</lag>
      <rate_limit>ftcbed/elevator/rate-limit-rad_sec</rate_limit>
      <clipto>
        <min>ftcbed/elevator/fault-min-rad</min>
        <max>ftcbed/elevator/fault-max-rad</max>
      </clipto>
      <output>fcs/elevator-pos-rad</output>
    </actuator>
  </channel>

  <channel name="throttle">
    <fcs_function name="ftcbed/throttle-faulted-cmd-norm">
      <function>
        <sum>
          <product>
            <property>ftcbed/fault/throttle-effectiveness</property>
            <property>fcs/throttle-cmd-norm</property>
          </product>
          <property>ftcbed/fault/throttle-bias</property>
        </sum>
      </function>
      <output>ftcbed/throttle-faulted-cmd-norm</output>
    </fcs_function>

    <actuator name="fcs/throttle-actuator">
      <input>ftcbed/throttle-faulted-cmd-norm</input>
      <clipto>
        <min>0.0</min>
        <max>1.0</max>
      </clipto>
      <output>ftcbed/throttle-applied-norm</output>
    </actuator>

    <fcs_function name="ftcbed/thrust-demand-lbf">
      <function>
        <product>
          <property>ftcbed/throttle-applied-norm</property>
          <property>propulsion/thrust-max-lbf</property>
        </product>
      </function>
      <output>fcs/throttle-pos-norm</output>
    </fcs_function>
  </channel>

  <channel name="lateral">
    <!-- first in the run(): the hold's command of the previous run() (see the header) -->
    <fcs_function name="ftcbed/aileron-in-rad">
      <function>
        <ifthen>
          <nq><property>ftcbed/lateral/hold-on</property><value>0.0</value></nq>
          <property>ftcbed/lateral/aileron-cmd</property>
          <property>ftcbed/aileron-cmd-rad</property>
        </ifthen>
      </function>
      <output>ftcbed/aileron-in-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/rudder-in-rad">
      <function>
        <ifthen>
          <nq><property>ftcbed/lateral/hold-on</property><value>0.0</value></nq>
          <property>ftcbed/lateral/rudder-cmd</property>
          <property>ftcbed/rudder-cmd-rad</property>
        </ifthen>
      </function>
      <output>ftcbed/rudder-in-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/aileron/lag-1_sec">
      <function><quotient><value>1.0</value><property>ftcbed/aileron/tau-sec</property></quotient></function>
      <output>ftcbed/aileron/lag-1_sec</output>
    </fcs_function>
    <fcs_function name="ftcbed/rudder/lag-1_sec">
      <function><quotient><value>1.0</value><property>ftcbed/rudder/tau-sec</property></quotient></function>
      <output>ftcbed/rudder/lag-1_sec</output>
    </fcs_function>
    <fcs_function name="ftcbed/aileron/min-rad">
      <function><product><value>-1.0</value><property>ftcbed/aileron/max-rad</property></product></function>
      <output>ftcbed/aileron/min-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/rudder/min-rad">
      <function><product><value>-1.0</value><property>ftcbed/rudder/max-rad</property></product></function>
      <output>ftcbed/rudder/min-rad</output>
    </fcs_function>

    <actuator name="fcs/aileron-actuator">
      <input>ftcbed/aileron-in-rad</input>
      <lag>ftcbed/aileron/lag-1_sec</lag>
      <clipto>
        <min>ftcbed/aileron/min-rad</min>
        <max>ftcbed/aileron/max-rad</max>
      </clipto>
      <output>fcs/aileron-pos-rad</output>
    </actuator>

    <actuator name="fcs/rudder-actuator">
      <input>ftcbed/rudder-in-rad</input>
      <lag>ftcbed/rudder/lag-1_sec</lag>
      <clipto>
        <min>ftcbed/rudder/min-rad</min>
        <max>ftcbed/rudder/max-rad</max>
      </clipto>
      <output>fcs/rudder-pos-rad</output>
    </actuator>
  </channel>

</system>
