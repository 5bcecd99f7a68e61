<?xml version="1.0"?>
<!--
  Aerosonde small UAV of Beard & McLain, "Small Unmanned Aircraft: Theory and Practice"
  (Princeton, 2012), Appendix E: the 2012 parameter set with the quasi-linear aerodynamics,
  the nonlinear C_L/C_D blending of chapter 4 and the simple propeller model.

  Conventions
  - Lengths, areas, mass and inertia are entered in JSBSim's English units with exact conversion
    factors (1 ft = 0.3048 m, 1 slug = 14.59390294 kg); the SI value of the book is in each comment.
    JSBSim's own KG*M2 factor is inexact at the 1e-4 level, hence the hand conversion.
  - Air density is the constant 1.2682 kg/m^3 of the book: dynamic pressure is computed here from
    velocities/vt-fps (JSBSim's atmosphere gives 1.2133 kg/m^3 at 100 m and cannot be overridden).
  - Inputs (written by the attitude autopilot, or directly for open-loop flight):
      fcs/delta-e-rad, fcs/delta-a-rad, fcs/delta-r-rad   surfaces, rad (book signs)
      fcs/delta-t-norm                                    throttle, [0, 1]
  - Earth: a spherical, non-rotating planet 100 times the Earth's radius, J2 = 0, with GM chosen for
    g = 9.81 m/s^2 at 200 m: a flat earth to better than 1 mm over the formation scenario.
  - No contact points: ground contact is detected by the Python environment.
-->
<fdm_config name="aerosonde" version="2.0" release="BETA"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="http://jsbsim.sourceforge.net/JSBSim.xsd">

  <fileheader>
    <author>majppo project</author>
    <filecreationdate>2026-12-12</filecreationdate>
    <version>1.0</version>
    <description>Beard and McLain (2012) Aerosonde with a PX4-style attitude autopilot</description>
    <reference refID="BeardMcLain2012" author="R. W. Beard, T. W. McLain"
               title="Small Unmanned Aircraft: Theory and Practice, Appendix E" date="2012"/>
  </fileheader>

  <planet name="flat-earth">
    <description>Spherical, non-rotating, J2 = 0, radius 6378137 m x 100, GM = 9.81 (R + 200 m)^2</description>
    <semimajor_axis unit="FT">2092564632.545932</semimajor_axis>
    <semiminor_axis unit="FT">2092564632.545932</semiminor_axis>
    <rotation_rate unit="RAD/SEC">0.0</rotation_rate>
    <GM unit="FT3/SEC2">1.4093279945102546e+20</GM>
    <J2>0.0</J2>
  </planet>

  <metrics>
    <wingarea unit="FT2"> 5.920150729190348 </wingarea>  <!-- S = 0.55 m^2 -->
    <wingspan unit="FT"> 9.5 </wingspan>                  <!-- b = 2.8956 m -->
    <chord unit="FT"> 0.6231627296587926 </chord>          <!-- c = 0.18994 m -->
    <!-- The aero reference point is the CG: the book's moments are taken about the CG. -->
    <location name="AERORP" unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="VRP" unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>

  <mass_balance negated_crossproduct_inertia="false">
    <ixx unit="SLUG*FT2"> 0.6080462358641777 </ixx>   <!-- Jx  = 0.8244 kg m^2 -->
    <iyy unit="SLUG*FT2"> 0.8371330394296964 </iyy>   <!-- Jy  = 1.135 kg m^2 -->
    <izz unit="SLUG*FT2"> 1.29737182057871 </izz>     <!-- Jz  = 1.759 kg m^2 -->
    <ixz unit="SLUG*FT2"> 0.08880248277298276 </ixz>  <!-- Jxz = 0.1204 kg m^2, book sign -->
    <emptywt unit="LBS"> 29.76240539495847 </emptywt> <!-- m = 13.5 kg -->
    <location name="CG" unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    <!-- Airframe uncertainty (the scenario's randomize.mass): JSBSim's empty weight is fixed at load,
         so a factor s is a point mass at the CG of (s - 1) x the empty weight, negative below 1,
         written by Python to inertia/pointmass-weight-lbs[0]; 0 is the book's aircraft. -->
    <pointmass name="randomize-mass">
      <weight unit="LBS"> 0 </weight>
      <location unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
    </pointmass>
  </mass_balance>

  <!-- No contact points: ground contact is detected by the Python environment. -->
  <ground_reactions/>

  <propulsion/>

  <system file="attitude-autopilot"/>

  <external_reactions>
    <!-- Simple propeller of the book: T = 1/2 rho S_prop C_prop ((k_motor dt)^2 - Va^2) along body x,
         at the CG. JSBSim's electric engine cannot express it. -->
    <force name="propeller" frame="BODY" unit="LBS">
      <function>
        <description>Propeller thrust, lbf</description>
        <product>
          <value>0.5</value>
          <property>aero/rho-slug_ft3</property>
          <property>propulsion/S-prop-ft2</property>
          <property>propulsion/C-prop</property>
          <difference>
            <pow>
              <product>
                <property>propulsion/k-motor-fps</property>
                <property>fcs/delta-t-norm</property>
              </product>
              <value>2</value>
            </pow>
            <product> <property>velocities/vt-fps</property> <property>velocities/vt-fps</property> </product>
          </difference>
        </product>
      </function>
      <location unit="IN"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
      <direction> <x> 1 </x> <y> 0 </y> <z> 0 </z> </direction>
    </force>
  </external_reactions>

  <aerodynamics>

    <!-- Airframe uncertainty (the scenario's randomize: section, jsbsim_env.simulation.airframe): per-episode
         factors on chosen parameters, written from Python after each reset; 1 is the book's value.
         JSBSim's inertia tensor is fixed at load, so randomize/inertia, a factor s on Jx, Jy, Jz and
         Jxz together, divides the three moments instead: J dw/dt = M - w x J w is homogeneous in J,
         so (s J) dw/dt = M - w x (s J) w is J dw/dt = M / s - w x J w, the same motion. -->
    <property value="1">randomize/inertia</property>
    <property value="1">randomize/C_L_alpha</property>
    <property value="1">randomize/C_D_p</property>
    <property value="1">randomize/C_m_alpha</property>
    <property value="1">randomize/C_m_q</property>
    <property value="1">randomize/k_motor</property>

    <!-- Parameters of the 2012 set (book Table E.2); C_D0, C_D_alpha and epsilon belong to the
         linear drag form, which this model does not use. -->
    <function name="aero/rho-slug_ft3">
      <description>Air density, constant: 1.2682 kg/m^3 in slug/ft^3</description>
      <value>0.0024607142450166763</value>
    </function>
    <function name="aero/M">
      <description>Transition rate M of the blending function sigma(alpha)</description>
      <value>50.0</value>
    </function>
    <function name="aero/alpha0-rad">
      <description>Stall angle alpha_0 of the blending function, rad</description>
      <value>0.4712</value>
    </function>
    <function name="aero/oswald-e">
      <description>Oswald efficiency factor e of the drag polar</description>
      <value>0.9</value>
    </function>
    <function name="propulsion/S-prop-ft2">
      <description>Propeller disc area S_prop = 0.2027 m^2, in ft^2</description>
      <value>2.1818446414670603</value>
    </function>
    <function name="propulsion/C-prop">
      <description>Propeller efficiency coefficient C_prop</description>
      <value>1.0</value>
    </function>
    <function name="propulsion/k-motor-fps">
      <description>Motor constant k_motor = 80 m/s, in ft/s</description>
      <product> <value>262.4671916010499</value> <property>randomize/k_motor</property> </product>
    </function>
    <function name="propulsion/k-Tp">
      <description>Propeller torque constant k_Tp (zero in the 2012 set)</description>
      <value>0.0</value>
    </function>
    <function name="propulsion/k-Omega">
      <description>Propeller speed constant k_Omega (zero in the 2012 set)</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CL0">
      <description>Lift coefficient at zero alpha</description>
      <value>0.28</value>
    </function>
    <function name="aero/coefficient/CLalpha">
      <description>Lift curve slope, per rad</description>
      <product> <value>3.45</value> <property>randomize/C_L_alpha</property> </product>
    </function>
    <function name="aero/coefficient/CLq">
      <description>Lift due to pitch rate, per unit c q / (2 Va)</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CLde">
      <description>Lift due to elevator, per rad</description>
      <value>-0.36</value>
    </function>
    <function name="aero/coefficient/CDp">
      <description>Parasitic drag coefficient of the quadratic drag polar</description>
      <product> <value>0.0437</value> <property>randomize/C_D_p</property> </product>
    </function>
    <function name="aero/coefficient/CDq">
      <description>Drag due to pitch rate, per unit c q / (2 Va)</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CDde">
      <description>Drag due to elevator, per rad</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CY0">
      <description>Side force at zero sideslip</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CYbeta">
      <description>Side force due to sideslip, per rad</description>
      <value>-0.98</value>
    </function>
    <function name="aero/coefficient/CYp">
      <description>Side force due to roll rate, per unit b p / (2 Va)</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CYr">
      <description>Side force due to yaw rate, per unit b r / (2 Va)</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CYda">
      <description>Side force due to aileron, per rad</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/CYdr">
      <description>Side force due to rudder, per rad</description>
      <value>-0.17</value>
    </function>
    <function name="aero/coefficient/Cl0">
      <description>Rolling moment at zero sideslip</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/Clbeta">
      <description>Rolling moment due to sideslip, per rad</description>
      <value>-0.12</value>
    </function>
    <function name="aero/coefficient/Clp">
      <description>Roll damping, per unit b p / (2 Va)</description>
      <value>-0.26</value>
    </function>
    <function name="aero/coefficient/Clr">
      <description>Rolling moment due to yaw rate, per unit b r / (2 Va)</description>
      <value>0.14</value>
    </function>
    <function name="aero/coefficient/Clda">
      <description>Rolling moment due to aileron, per rad</description>
      <value>0.08</value>
    </function>
    <function name="aero/coefficient/Cldr">
      <description>Rolling moment due to rudder, per rad</description>
      <value>0.105</value>
    </function>
    <function name="aero/coefficient/Cm0">
      <description>Pitching moment at zero alpha</description>
      <value>-0.02338</value>
    </function>
    <function name="aero/coefficient/Cmalpha">
      <description>Pitching moment due to alpha, per rad</description>
      <product> <value>-0.38</value> <property>randomize/C_m_alpha</property> </product>
    </function>
    <function name="aero/coefficient/Cmq">
      <description>Pitch damping, per unit c q / (2 Va)</description>
      <product> <value>-3.6</value> <property>randomize/C_m_q</property> </product>
    </function>
    <function name="aero/coefficient/Cmde">
      <description>Pitching moment due to elevator, per rad</description>
      <value>-0.5</value>
    </function>
    <function name="aero/coefficient/Cn0">
      <description>Yawing moment at zero sideslip</description>
      <value>0.0</value>
    </function>
    <function name="aero/coefficient/Cnbeta">
      <description>Yawing moment due to sideslip, per rad</description>
      <value>0.25</value>
    </function>
    <function name="aero/coefficient/Cnp">
      <description>Yawing moment due to roll rate, per unit b p / (2 Va)</description>
      <value>0.022</value>
    </function>
    <function name="aero/coefficient/Cnr">
      <description>Yaw damping, per unit b r / (2 Va)</description>
      <value>-0.35</value>
    </function>
    <function name="aero/coefficient/Cnda">
      <description>Yawing moment due to aileron, per rad</description>
      <value>0.06</value>
    </function>
    <function name="aero/coefficient/Cndr">
      <description>Yawing moment due to rudder, per rad</description>
      <value>-0.032</value>
    </function>

    <function name="aero/qbar-uav-psf">
      <description>Dynamic pressure with the book's constant density: 1/2 rho Va^2</description>
      <product>
        <value>0.5</value>
        <property>aero/rho-slug_ft3</property>
        <product> <property>velocities/vt-fps</property> <property>velocities/vt-fps</property> </product>
      </product>
    </function>

    <function name="aero/qbarS-uav-lbs">
      <description>Dynamic pressure times wing area</description>
      <product>
        <property>aero/qbar-uav-psf</property>
        <property>metrics/Sw-sqft</property>
      </product>
    </function>

    <function name="aero/exp-minus">
      <description>exp(-M (alpha - alpha_0)) of the blending function</description>
      <exp> <product> <value>-1</value> <property>aero/M</property> <difference> <property>aero/alpha-rad</property> <property>aero/alpha0-rad</property> </difference> </product> </exp>
    </function>

    <function name="aero/exp-plus">
      <description>exp(M (alpha + alpha_0)) of the blending function</description>
      <exp> <product> <property>aero/M</property> <sum> <property>aero/alpha-rad</property> <property>aero/alpha0-rad</property> </sum> </product> </exp>
    </function>

    <function name="aero/sigma">
      <description>Blending between linear and flat-plate lift (book eq. 4.10):
        sigma = (1 + e- + e+) / ((1 + e-)(1 + e+))</description>
      <quotient>
        <sum> <value>1</value> <property>aero/exp-minus</property> <property>aero/exp-plus</property> </sum>
        <product>
          <sum> <value>1</value> <property>aero/exp-minus</property> </sum>
          <sum> <value>1</value> <property>aero/exp-plus</property> </sum>
        </product>
      </quotient>
    </function>

    <function name="aero/CL-linear">
      <description>Linear lift C_L0 + C_L_alpha alpha</description>
      <sum>
        <property>aero/coefficient/CL0</property>
        <product> <property>aero/coefficient/CLalpha</property> <property>aero/alpha-rad</property> </product>
      </sum>
    </function>

    <function name="aero/CL-alpha">
      <description>C_L(alpha) = (1 - sigma)(C_L0 + C_L_alpha alpha) + sigma 2 sign(alpha) sin^2(alpha) cos(alpha)</description>
      <sum>
        <product>
          <difference> <value>1</value> <property>aero/sigma</property> </difference>
          <property>aero/CL-linear</property>
        </product>
        <product>
          <property>aero/sigma</property>
          <value>2</value>
          <sign> <property>aero/alpha-rad</property> </sign>
          <sin> <property>aero/alpha-rad</property> </sin> <sin> <property>aero/alpha-rad</property> </sin>
          <cos> <property>aero/alpha-rad</property> </cos>
        </product>
      </sum>
    </function>

    <function name="aero/pi-e-AR">
      <description>pi e AR of the drag polar, aspect ratio AR = b^2 / S = 15.244544 (a derived constant,
        entered as a value so that JSBSim folds it)</description>
      <value>43.102933516479794</value>
    </function>

    <function name="aero/CD-alpha">
      <description>C_D(alpha) = C_Dp + (C_L0 + C_L_alpha alpha)^2 / (pi e AR)</description>
      <sum>
        <property>aero/coefficient/CDp</property>
        <quotient>
          <product> <property>aero/CL-linear</property> <property>aero/CL-linear</property> </product>
          <property>aero/pi-e-AR</property>
        </quotient>
      </sum>
    </function>

    <!-- Forces in the stability frame (rotated by alpha only, as in the book): JSBSim takes X as
         +drag and Z as +lift and negates them; Y is the body-y side force. One function per axis
         keeps the frame cheap; each term is the book's, with the coefficients defined above. -->
    <axis name="X" frame="STABILITY">
      <function name="aero/force/drag">
        <description>Drag: qbar S [C_D(alpha) + C_Dq c q/(2Va) + C_D_delta_e delta_e]</description>
        <product>
          <property>aero/qbarS-uav-lbs</property>
          <sum>
          <property>aero/CD-alpha</property>
          <product> <property>aero/coefficient/CDq</property> <property>aero/ci2vel</property> <property>velocities/q-aero-rad_sec</property> </product>
          <product> <property>aero/coefficient/CDde</property> <property>fcs/delta-e-rad</property> </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="Y" frame="STABILITY">
      <function name="aero/force/side">
        <description>Side force: qbar S [C_Y0 + C_Y_beta beta + C_Yp b p/(2Va) + C_Yr b r/(2Va) + C_Y_delta_a delta_a + C_Y_delta_r delta_r]</description>
        <product>
          <property>aero/qbarS-uav-lbs</property>
          <sum>
          <property>aero/coefficient/CY0</property>
          <product> <property>aero/coefficient/CYbeta</property> <property>aero/beta-rad</property> </product>
          <product> <property>aero/coefficient/CYp</property> <property>aero/bi2vel</property> <property>velocities/p-aero-rad_sec</property> </product>
          <product> <property>aero/coefficient/CYr</property> <property>aero/bi2vel</property> <property>velocities/r-aero-rad_sec</property> </product>
          <product> <property>aero/coefficient/CYda</property> <property>fcs/delta-a-rad</property> </product>
          <product> <property>aero/coefficient/CYdr</property> <property>fcs/delta-r-rad</property> </product>
          </sum>
        </product>
      </function>
    </axis>
    <axis name="Z" frame="STABILITY">
      <function name="aero/force/lift">
        <description>Lift: qbar S [C_L(alpha) + C_Lq c q/(2Va) + C_L_delta_e delta_e]</description>
        <product>
          <property>aero/qbarS-uav-lbs</property>
          <sum>
          <property>aero/CL-alpha</property>
          <product> <property>aero/coefficient/CLq</property> <property>aero/ci2vel</property> <property>velocities/q-aero-rad_sec</property> </product>
          <product> <property>aero/coefficient/CLde</property> <property>fcs/delta-e-rad</property> </product>
          </sum>
        </product>
      </function>
    </axis>

    <!-- Moments in body axes about the CG (= the aero reference point). -->
    <axis name="ROLL">
      <function name="aero/moment/roll">
        <description>Rolling moment: qbar S b [C_l0 + C_l_beta beta + C_lp b p/(2Va) + C_lr b r/(2Va) + C_l_delta_a delta_a + C_l_delta_r delta_r] - k_Tp (k_Omega delta_t)^2</description>
        <quotient>
          <sum>
            <product>
              <property>aero/qbarS-uav-lbs</property> <property>metrics/bw-ft</property>
              <sum>
              <property>aero/coefficient/Cl0</property>
              <product> <property>aero/coefficient/Clbeta</property> <property>aero/beta-rad</property> </product>
              <product> <property>aero/coefficient/Clp</property> <property>aero/bi2vel</property> <property>velocities/p-aero-rad_sec</property> </product>
              <product> <property>aero/coefficient/Clr</property> <property>aero/bi2vel</property> <property>velocities/r-aero-rad_sec</property> </product>
              <product> <property>aero/coefficient/Clda</property> <property>fcs/delta-a-rad</property> </product>
              <product> <property>aero/coefficient/Cldr</property> <property>fcs/delta-r-rad</property> </product>
              </sum>
            </product>
            <product> <value>-1</value> <property>propulsion/k-Tp</property>
              <pow> <product> <property>propulsion/k-Omega</property> <property>fcs/delta-t-norm</property> </product> <value>2</value> </pow>
            </product>
          </sum>
          <property>randomize/inertia</property>
        </quotient>
      </function>
    </axis>
    <axis name="PITCH">
      <function name="aero/moment/pitch">
        <description>Pitching moment: qbar S c [C_m0 + C_m_alpha alpha + C_mq c q/(2Va) + C_m_delta_e delta_e]</description>
        <quotient>
          <product>
            <property>aero/qbarS-uav-lbs</property> <property>metrics/cbarw-ft</property>
            <sum>
            <property>aero/coefficient/Cm0</property>
            <product> <property>aero/coefficient/Cmalpha</property> <property>aero/alpha-rad</property> </product>
            <product> <property>aero/coefficient/Cmq</property> <property>aero/ci2vel</property> <property>velocities/q-aero-rad_sec</property> </product>
            <product> <property>aero/coefficient/Cmde</property> <property>fcs/delta-e-rad</property> </product>
            </sum>
          </product>
          <property>randomize/inertia</property>
        </quotient>
      </function>
    </axis>
    <axis name="YAW">
      <function name="aero/moment/yaw">
        <description>Yawing moment: qbar S b [C_n0 + C_n_beta beta + C_np b p/(2Va) + C_nr b r/(2Va) + C_n_delta_a delta_a + C_n_delta_r delta_r]</description>
        <quotient>
          <product>
            <property>aero/qbarS-uav-lbs</property> <property>metrics/bw-ft</property>
            <sum>
            <property>aero/coefficient/Cn0</property>
            <product> <property>aero/coefficient/Cnbeta</property> <property>aero/beta-rad</property> </product>
            <product> <property>aero/coefficient/Cnp</property> <property>aero/bi2vel</property> <property>velocities/p-aero-rad_sec</property> </product>
            <product> <property>aero/coefficient/Cnr</property> <property>aero/bi2vel</property> <property>velocities/r-aero-rad_sec</property> </product>
            <product> <property>aero/coefficient/Cnda</property> <property>fcs/delta-a-rad</property> </product>
            <product> <property>aero/coefficient/Cndr</property> <property>fcs/delta-r-rad</property> </product>
            </sum>
          </product>
          <property>randomize/inertia</property>
        </quotient>
      </function>
    </axis>

  </aerodynamics>
</fdm_config>
