<?xml version="1.0"?>
<!--
  ftcbed: the Aerosonde small UAV of Beard & McLain, "Small Unmanned Aircraft: Theory and
  Practice", Princeton University Press, 2012, appendix E (table E.2).

  This file (with systems/ftcbed_fcs.xml and engine/aerosonde_unit_motor.xml) is the ONLY
  copy of the airframe numbers in the repository. Every aerodynamic coefficient is declared
  once below as a property aero/coef/<NAME>; the aerodynamic functions multiply those
  properties, and fdm/airframe.py reads the same properties back through JSBSim, so the
  JSBSim plant and the ideal model use the same numbers by construction.
  See docs/aircraft.md for where each number comes from and what was chosen.

  Load with FGFDMExec(root=<repo>), set_engine_path("aircraft/engine"),
  set_systems_path("aircraft/systems"), load_model("aerosonde").
-->
<fdm_config name="aerosonde" version="2.0" release="ALPHA">

  <fileheader>
    <author>ftcbed</author>
    <description>Aerosonde UAV, Beard and McLain (2012) table E.2, for ftcbed</description>
    <reference refID="1" author="R. W. Beard, T. W. McLain"
               title="Small Unmanned Aircraft: Theory and Practice, appendix E" date="2012"/>
    <reference refID="2" author="R. W. Beard, T. W. McLain"
               title="uavbook supplement, mavsim aerosonde_parameters (lateral control set)" date="2019"/>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.55 </wingarea>
    <wingspan unit="M"> 2.8956 </wingspan>
    <chord unit="M"> 0.18994 </chord>
    <htailarea unit="M2"> 0.0 </htailarea>
    <htailarm unit="M"> 0.0 </htailarm>
    <vtailarea unit="M2"> 0.0 </vtailarea>
    <vtailarm unit="M"> 0.0 </vtailarm>
    <!-- Aerodynamic reference point at the CG: the coefficients are about the CG (Beard). -->
    <location name="AERORP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
    <location name="VRP" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </metrics>

  <!-- negated_crossproduct_inertia="false": ixz is Beard's J_xz = +integral(x z dm). -->
  <mass_balance negated_crossproduct_inertia="false">
    <ixx unit="KG*M2"> 0.8244 </ixx>
    <iyy unit="KG*M2"> 1.135 </iyy>
    <izz unit="KG*M2"> 1.759 </izz>
    <ixy unit="KG*M2"> 0.0 </ixy>
    <ixz unit="KG*M2"> 0.1204 </ixz>
    <iyz unit="KG*M2"> 0.0 </iyz>
    <emptywt unit="KG"> 13.5 </emptywt>
    <location name="CG" unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
  </mass_balance>

  <!-- JSBSim needs ground reactions to load; these only matter on the ground. -->
  <ground_reactions>
    <contact type="BOGEY" name="NOSE">
      <location unit="M"> <x> -0.60 </x> <y> 0.0 </y> <z> -0.25 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 2000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 200.0 </damping_coeff>
      <max_steer unit="DEG"> 0.0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="LEFT_MAIN">
      <location unit="M"> <x> 0.10 </x> <y> -0.40 </y> <z> -0.25 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 4000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 400.0 </damping_coeff>
      <max_steer unit="DEG"> 0.0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
    <contact type="BOGEY" name="RIGHT_MAIN">
      <location unit="M"> <x> 0.10 </x> <y> 0.40 </y> <z> -0.25 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <rolling_friction> 0.05 </rolling_friction>
      <spring_coeff unit="N/M"> 4000.0 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 400.0 </damping_coeff>
      <max_steer unit="DEG"> 0.0 </max_steer>
      <brake_group> NONE </brake_group>
      <retractable> 0 </retractable>
    </contact>
  </ground_reactions>

  <!--
    Electric "unit" motor (1 lbf per unit of fcs/throttle-pos-norm) and a direct thruster on
    the body x axis through the CG (no thrust-line moment, as in Beard's and the paper's
    model). The FCS scales the applied throttle [0, 1] by propulsion/thrust-max-lbf.
  -->
  <propulsion>
    <property value="6.0"> propulsion/thrust-max-lbf </property>  <!-- 26.69 N -->
    <engine file="aerosonde_unit_motor">
      <thruster file="direct">
        <location unit="M"> <x> 0.0 </x> <y> 0.0 </y> <z> 0.0 </z> </location>
        <orient unit="DEG"> <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw> </orient>
      </thruster>
    </engine>
  </propulsion>

  <system file="ftcbed_fcs"/>
  <system file="ftcbed_lateral"/>  <!-- after ftcbed_fcs: its command acts from the next run() -->

  <!-- ftcbed's envelope for this airframe (the defaults of a scenario's envelope section,
       read by fdm/aircraft.py: aircraft_ranges) -->
  <property value="10.0">   ftcbed/envelope/airspeed-min-mps </property>
  <property value="50.0">   ftcbed/envelope/airspeed-max-mps </property>
  <property value="0.4363323129985824"> ftcbed/envelope/alpha-stall-rad </property>  <!-- 25 deg -->

  <aerodynamics>
    <!-- ================= coefficients: the single source (per rad) ================= -->
    <!-- Longitudinal, Beard & McLain (2012) table E.2 -->
    <property value="0.28">     aero/coef/CL0 </property>
    <property value="3.45">     aero/coef/CLalpha </property>
    <property value="0.0">      aero/coef/CLq </property>
    <property value="-0.36">    aero/coef/CLde </property>
    <property value="0.0437">   aero/coef/CDp </property>
    <property value="0.9">      aero/coef/oswald </property>
    <property value="0.0">      aero/coef/CDq </property>
    <property value="0.0">      aero/coef/CDde </property>
    <property value="-0.02338"> aero/coef/Cm0 </property>
    <property value="-0.38">    aero/coef/Cmalpha </property>
    <property value="-3.6">     aero/coef/Cmq </property>
    <property value="-0.5">     aero/coef/Cmde </property>
    <!-- Beard's stall blending sigma(alpha) (M, alpha0), floored to exactly 0 below
         stall-sigma-floor (see docs/aircraft.md) -->
    <property value="50.0">     aero/coef/stall-M </property>
    <property value="0.4712">   aero/coef/stall-alpha0-rad </property>
    <property value="1.0e-6">   aero/coef/stall-sigma-floor </property>
    <!-- Lateral-directional stability derivatives: Beard & McLain (2012) table E.2 -->
    <property value="-0.98">    aero/coef/CYbeta </property>
    <property value="0.0">      aero/coef/CYp </property>
    <property value="0.0">      aero/coef/CYr </property>
    <property value="-0.12">    aero/coef/Clbeta </property>
    <property value="-0.26">    aero/coef/Clp </property>
    <property value="0.14">     aero/coef/Clr </property>
    <property value="0.25">     aero/coef/Cnbeta </property>
    <property value="0.022">    aero/coef/Cnp </property>
    <property value="-0.35">    aero/coef/Cnr </property>
    <!-- Lateral-directional CONTROL derivatives: Beard & McLain's revised Aerosonde set
         (uavbook supplement / mavsim aerosonde_parameters), not table E.2, whose
         Cl_dr > Cl_da and Cn_da > |Cn_dr| make the aileron and rudder swap roles. -->
    <property value="0.075">    aero/coef/CYda </property>
    <property value="0.19">     aero/coef/CYdr </property>
    <property value="0.17">     aero/coef/Clda </property>
    <property value="0.0024">   aero/coef/Cldr </property>
    <property value="-0.011">   aero/coef/Cnda </property>
    <property value="-0.069">   aero/coef/Cndr </property>

    <!-- ================= air-relative body rates ================= -->
    <!-- JSBSim's p/q/r-aero (body rates minus JSBSim's own rotational turbulence) minus the
         rotational gust the plant writes into ftcbed/gust/{p,q,r}-rad_sec (declared in
         systems/ftcbed_fcs.xml, default 0). -->
    <function name="aero/ftcbed/q-aero-rad_sec">
      <difference>
        <property>velocities/q-aero-rad_sec</property>
        <property>ftcbed/gust/q-rad_sec</property>
      </difference>
    </function>
    <function name="aero/ftcbed/p-aero-rad_sec">
      <difference>
        <property>velocities/p-aero-rad_sec</property>
        <property>ftcbed/gust/p-rad_sec</property>
      </difference>
    </function>
    <function name="aero/ftcbed/r-aero-rad_sec">
      <difference>
        <property>velocities/r-aero-rad_sec</property>
        <property>ftcbed/gust/r-rad_sec</property>
      </difference>
    </function>

    <!-- c/(2V) and b/(2V) with the true airspeed of THIS frame. (JSBSim's own aero/ci2vel and
         aero/bi2vel are updated inside FGAerodynamics::Run AFTER these pre-functions are
         evaluated, i.e. they would be one frame old here.) -->
    <function name="aero/ftcbed/c-over-2V-sec">
      <quotient>
        <property>metrics/cbarw-ft</property>
        <product><value>2.0</value><max><property>velocities/vt-fps</property><value>0.1</value></max></product>
      </quotient>
    </function>
    <function name="aero/ftcbed/b-over-2V-sec">
      <quotient>
        <property>metrics/bw-ft</property>
        <product><value>2.0</value><max><property>velocities/vt-fps</property><value>0.1</value></max></product>
      </quotient>
    </function>

    <!-- Beard's sigma(alpha) = (1 + e^(-M(a-a0)) + e^(M(a+a0))) / ((1 + e^(-M(a-a0)))(1 + e^(M(a+a0)))) -->
    <function name="aero/ftcbed/stall-sigma-beard">
      <quotient>
        <sum>
          <value>1.0</value>
          <exp><product><value>-1.0</value><property>aero/coef/stall-M</property>
            <difference><property>aero/alpha-rad</property><property>aero/coef/stall-alpha0-rad</property></difference>
          </product></exp>
          <exp><product><property>aero/coef/stall-M</property>
            <sum><property>aero/alpha-rad</property><property>aero/coef/stall-alpha0-rad</property></sum>
          </product></exp>
        </sum>
        <product>
          <sum><value>1.0</value>
            <exp><product><value>-1.0</value><property>aero/coef/stall-M</property>
              <difference><property>aero/alpha-rad</property><property>aero/coef/stall-alpha0-rad</property></difference>
            </product></exp>
          </sum>
          <sum><value>1.0</value>
            <exp><product><property>aero/coef/stall-M</property>
              <sum><property>aero/alpha-rad</property><property>aero/coef/stall-alpha0-rad</property></sum>
            </product></exp>
          </sum>
        </product>
      </quotient>
    </function>
    <!-- sigma = max(0, (sigma_beard - floor)/(1 - floor)): continuous, within 1e-6 of Beard's,
         and exactly 0 for |alpha| below about 0.195 rad (11.2 deg), so the lift is exactly the
         linear model in normal flight. -->
    <function name="aero/ftcbed/stall-sigma">
      <max>
        <value>0.0</value>
        <quotient>
          <difference><property>aero/ftcbed/stall-sigma-beard</property><property>aero/coef/stall-sigma-floor</property></difference>
          <difference><value>1.0</value><property>aero/coef/stall-sigma-floor</property></difference>
        </quotient>
      </max>
    </function>

    <!-- ================= coefficients as functions of the state ================= -->
    <!-- attached-flow lift CL0 + CLalpha alpha (also used by the drag polar) -->
    <function name="aero/ftcbed/CL-alpha-part">
      <sum>
        <property>aero/coef/CL0</property>
        <product><property>aero/coef/CLalpha</property><property>aero/alpha-rad</property></product>
      </sum>
    </function>
    <!-- C_L = (1-sigma)(CL0 + CLalpha a) + sigma 2 sign(a) sin^2(a) cos(a)
               + CLq c q_aero/(2V) + CLde de -->
    <function name="aero/ftcbed/CL">
      <sum>
        <product>
          <difference><value>1.0</value><property>aero/ftcbed/stall-sigma</property></difference>
          <property>aero/ftcbed/CL-alpha-part</property>
        </product>
        <product>
          <property>aero/ftcbed/stall-sigma</property>
          <value>2.0</value>
          <sign><property>aero/alpha-rad</property></sign>
          <sin><property>aero/alpha-rad</property></sin>
          <sin><property>aero/alpha-rad</property></sin>
          <cos><property>aero/alpha-rad</property></cos>
        </product>
        <product>
          <property>aero/coef/CLq</property><property>aero/ftcbed/c-over-2V-sec</property><property>aero/ftcbed/q-aero-rad_sec</property>
        </product>
        <product><property>aero/coef/CLde</property><property>fcs/elevator-pos-rad</property></product>
      </sum>
    </function>
    <!-- C_D = CDp + (CL0 + CLalpha a)^2/(pi e AR) + CDq c q_aero/(2V) + CDde |de|, AR = b^2/S -->
    <function name="aero/ftcbed/CD">
      <sum>
        <property>aero/coef/CDp</property>
        <quotient>
          <pow><property>aero/ftcbed/CL-alpha-part</property><value>2.0</value></pow>
          <product>
            <pi/>
            <property>aero/coef/oswald</property>
            <quotient>
              <pow><property>metrics/bw-ft</property><value>2.0</value></pow>
              <property>metrics/Sw-sqft</property>
            </quotient>
          </product>
        </quotient>
        <product>
          <property>aero/coef/CDq</property><property>aero/ftcbed/c-over-2V-sec</property><property>aero/ftcbed/q-aero-rad_sec</property>
        </product>
        <product><property>aero/coef/CDde</property><abs><property>fcs/elevator-pos-rad</property></abs></product>
      </sum>
    </function>
    <!-- C_m = Cm0 + Cmalpha a + Cmq c q_aero/(2V) + Cmde de -->
    <function name="aero/ftcbed/Cm">
      <sum>
        <property>aero/coef/Cm0</property>
        <product><property>aero/coef/Cmalpha</property><property>aero/alpha-rad</property></product>
        <product>
          <property>aero/coef/Cmq</property><property>aero/ftcbed/c-over-2V-sec</property><property>aero/ftcbed/q-aero-rad_sec</property>
        </product>
        <product><property>aero/coef/Cmde</property><property>fcs/elevator-pos-rad</property></product>
      </sum>
    </function>
    <!-- C_Y = CYbeta b + CYp b p/(2V) + CYr b r/(2V) + CYda da + CYdr dr -->
    <function name="aero/ftcbed/CY">
      <sum>
        <product><property>aero/coef/CYbeta</property><property>aero/beta-rad</property></product>
        <product><property>aero/coef/CYp</property><property>aero/ftcbed/b-over-2V-sec</property><property>aero/ftcbed/p-aero-rad_sec</property></product>
        <product><property>aero/coef/CYr</property><property>aero/ftcbed/b-over-2V-sec</property><property>aero/ftcbed/r-aero-rad_sec</property></product>
        <product><property>aero/coef/CYda</property><property>fcs/aileron-pos-rad</property></product>
        <product><property>aero/coef/CYdr</property><property>fcs/rudder-pos-rad</property></product>
      </sum>
    </function>
    <!-- C_l (roll) = Clbeta b + Clp b p/(2V) + Clr b r/(2V) + Clda da + Cldr dr -->
    <function name="aero/ftcbed/Croll">
      <sum>
        <product><property>aero/coef/Clbeta</property><property>aero/beta-rad</property></product>
        <product><property>aero/coef/Clp</property><property>aero/ftcbed/b-over-2V-sec</property><property>aero/ftcbed/p-aero-rad_sec</property></product>
        <product><property>aero/coef/Clr</property><property>aero/ftcbed/b-over-2V-sec</property><property>aero/ftcbed/r-aero-rad_sec</property></product>
        <product><property>aero/coef/Clda</property><property>fcs/aileron-pos-rad</property></product>
        <product><property>aero/coef/Cldr</property><property>fcs/rudder-pos-rad</property></product>
      </sum>
    </function>
    <!-- C_n (yaw) = Cnbeta b + Cnp b p/(2V) + Cnr b r/(2V) + Cnda da + Cndr dr -->
    <function name="aero/ftcbed/Cyaw">
      <sum>
        <product><property>aero/coef/Cnbeta</property><property>aero/beta-rad</property></product>
        <product><property>aero/coef/Cnp</property><property>aero/ftcbed/b-over-2V-sec</property><property>aero/ftcbed/p-aero-rad_sec</property></product>
        <product><property>aero/coef/Cnr</property><property>aero/ftcbed/b-over-2V-sec</property><property>aero/ftcbed/r-aero-rad_sec</property></product>
        <product><property>aero/coef/Cnda</property><property>fcs/aileron-pos-rad</property></product>
        <product><property>aero/coef/Cndr</property><property>fcs/rudder-pos-rad</property></product>
      </sum>
    </function>

    <!-- ================= forces (wind axes) and moments (body axes, about the CG) ========= -->
    <axis name="LIFT">
      <function name="aero/force/lift-lbf">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/ftcbed/CL</property></product>
      </function>
    </axis>
    <axis name="DRAG">
      <function name="aero/force/drag-lbf">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/ftcbed/CD</property></product>
      </function>
    </axis>
    <axis name="SIDE">
      <function name="aero/force/side-lbf">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/ftcbed/CY</property></product>
      </function>
    </axis>
    <axis name="ROLL">
      <function name="aero/moment/roll-lbsft">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/ftcbed/Croll</property></product>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch-lbsft">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property><property>aero/ftcbed/Cm</property></product>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw-lbsft">
        <product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/ftcbed/Cyaw</property></product>
      </function>
    </axis>
  </aerodynamics>

</fdm_config>
