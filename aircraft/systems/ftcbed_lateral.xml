<?xml version="1.0"?>
<!--
  ftcbed's lateral "pilot" (not the studied controller): a wings-level + heading hold on
  aileron and rudder, evaluated by JSBSim's FCS in every run(). The one copy of the law, for
  the Aerosonde (aerosonde.xml includes this file after ftcbed_fcs) and for every wrapped
  aircraft (fdm/aircraft.py copies it next to the generated ftcbed_wrap and includes it after).

    e_psi    = atan2(sin(psi_ref - psi), cos(psi_ref - psi))            (rad, wrapped)
    phi_cmd  = clip(K_PSI * e_psi, +-PHI_MAX)                           (rad)
    e_phi    = phi_cmd - phi
    integral = clip(integral + (KI_KPHI * e_phi) * dt, +-LIMIT)         (state, read back)
    aileron  = clip(K_PHI * e_phi - K_P * p + integral, +-LIMIT)
    rudder   = clip(K_R * r, +-LIMIT)                                   (yaw damper)

  Units of the command: whatever the consumer takes (rad for the Aerosonde's actuators,
  normalised -1..1 for a wrapped aircraft's fcs/{aileron,rudder}-cmd-norm); the gains are
  declared by the consumer (ftcbed_fcs.xml: the Aerosonde's; ftcbed_wrap: zeros the plant
  replaces with the ones placed from the identified roll and yaw control power).

  Timing: the hold reads the state after this run()'s integration and writes
  ftcbed/lateral/{aileron,rudder}-cmd; the consumer (an earlier system) reads them at the
  START of the NEXT run(), before this file's channel runs again: the command acting over
  a step is the law at the state before the step, as when Python wrote it before run().
  The consumer passes them on only while ftcbed/lateral/hold-on is 1 (declared by the
  consumer with the gains; the plant sets it after the trim, so trim and identification see
  the plain command inputs).

  dt: ftcbed/lateral/dt-sec, written by the plant (1 / sim_rate_hz).
-->
<system name="ftcbed_lateral">
  <property value="0.0"> ftcbed/lateral/heading-ref-rad </property>
  <property value="0.0"> ftcbed/lateral/dt-sec </property>
  <property value="0.0"> ftcbed/lateral/integral </property>

  <channel name="ftcbed lateral hold">
    <fcs_function name="ftcbed/lateral/heading-diff-rad">
      <function>
        <difference>
          <property>ftcbed/lateral/heading-ref-rad</property>
          <property>attitude/psi-rad</property>
        </difference>
      </function>
      <output>ftcbed/lateral/heading-diff-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/lateral/heading-error-rad">
      <function>
        <atan2>
          <sin><property>ftcbed/lateral/heading-diff-rad</property></sin>
          <cos><property>ftcbed/lateral/heading-diff-rad</property></cos>
        </atan2>
      </function>
      <output>ftcbed/lateral/heading-error-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/lateral/phi-cmd-rad">
      <function>
        <product>
          <property>ftcbed/lateral/k-psi</property>
          <property>ftcbed/lateral/heading-error-rad</property>
        </product>
      </function>
      <clipto>
        <min>ftcbed/lateral/phi-min-rad</min>
        <max>ftcbed/lateral/phi-max-rad</max>
      </clipto>
      <output>ftcbed/lateral/phi-cmd-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/lateral/phi-error-rad">
      <function>
        <difference>
          <property>ftcbed/lateral/phi-cmd-rad</property>
          <property>attitude/phi-rad</property>
        </difference>
      </function>
      <output>ftcbed/lateral/phi-error-rad</output>
    </fcs_function>
    <fcs_function name="ftcbed/lateral/integral-next">
      <function>
        <sum>
          <property>ftcbed/lateral/integral</property>
          <product>
            <property>ftcbed/lateral/ki-kphi</property>
            <property>ftcbed/lateral/phi-error-rad</property>
            <property>ftcbed/lateral/dt-sec</property>
          </product>
        </sum>
      </function>
      <clipto>
        <min>ftcbed/lateral/min-cmd</min>
        <max>ftcbed/lateral/max-cmd</max>
      </clipto>
      <output>ftcbed/lateral/integral</output>
    </fcs_function>
    <fcs_function name="ftcbed/lateral/aileron-cmd">
      <function>
        <sum>
          <difference>
            <product>
              <property>ftcbed/lateral/k-phi</property>
              <property>ftcbed/lateral/phi-error-rad</property>
            </product>
            <product>
              <property>ftcbed/lateral/k-p</property>
              <property>velocities/p-rad_sec</property>
            </product>
          </difference>
          <property>ftcbed/lateral/integral</property>
        </sum>
      </function>
      <clipto>
        <min>ftcbed/lateral/min-cmd</min>
        <max>ftcbed/lateral/max-cmd</max>
      </clipto>
      <output>ftcbed/lateral/aileron-cmd</output>
    </fcs_function>
    <fcs_function name="ftcbed/lateral/rudder-cmd">
      <function>
        <product>
          <property>ftcbed/lateral/k-r</property>
          <property>velocities/r-rad_sec</property>
        </product>
      </function>
      <clipto>
        <min>ftcbed/lateral/min-cmd</min>
        <max>ftcbed/lateral/max-cmd</max>
      </clipto>
      <output>ftcbed/lateral/rudder-cmd</output>
    </fcs_function>
  </channel>
</system>
