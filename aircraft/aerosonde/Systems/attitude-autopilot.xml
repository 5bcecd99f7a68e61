<?xml version="1.0"?>
<!--
  Attitude autopilot of the paper (Appendix B): the PX4 fixed-wing attitude controller of 2016
  ("ECL" roll, pitch and yaw controllers, PX4 v1.4-v1.5) with the paper's Tables A1-A3 as defaults.
  It runs every frame, roll, then pitch, then yaw, then throttle:
    scaler = V_trim / max(V_a, V_min), V_a the airspeed
    attitude error / time constant -> Euler-rate setpoint (rate-limited) -> body-rate setpoint
    u = k_ff scaler rate_sp + k_p scaler^2 (rate_sp - rate) + clamp(I, +-IMAX), clipped to [-1, 1]
  Outputs map to the book's surfaces with a full scale of 1 rad:
    delta_e = -u_pitch, delta_a = +u_roll, delta_r = -u_yaw, delta_t = throttle command.
  Channels read Propagate's state (attitude/*, velocities/[uvw]-fps, velocities/[pqr]-rad_sec), which is
  current within the frame, so the loop sees the state it acts on (no one-frame lag).
  Every gain is a property: set them from Python (jsbsim_env.AutopilotGains) or configuration.
-->
<system name="attitude-autopilot">

  <!-- JSBSim restores every property declared here to its value below on each reset, except the
       persistent ones (the gains, set from Python): inputs, commands and integrators start at zero.
       Surface and throttle positions read by the aerodynamics and the propeller: written by the
       channels below in attitude hold, or directly from Python in open loop. -->
  <property value="0">fcs/delta-e-rad</property>
  <property value="0">fcs/delta-a-rad</property>
  <property value="0">fcs/delta-r-rad</property>
  <property value="0">fcs/delta-t-norm</property>
  <!-- 1: the autopilot drives the surfaces; 0: open loop (the channels do not run) -->
  <property value="0">ap/attitude-hold</property>
  <!-- Pitch attitude command theta_sp, rad -->
  <property value="0">ap/theta-cmd-rad</property>
  <!-- Roll attitude command phi_sp, rad -->
  <property value="0">ap/phi-cmd-rad</property>
  <!-- Throttle command, [0, 1] -->
  <property value="0">ap/throttle-cmd-norm</property>
  <!-- Airspeed scaler reference V_trim = 40 m/s (the mission speed) -->
  <property value="131.23359580052494" persistent="true">ap/airspeed-trim-fps</property>
  <!-- Airspeed floor of the scaler V_min = 15 m/s (stall margin) -->
  <property value="49.21259842519685" persistent="true">ap/airspeed-min-fps</property>
  <!-- g = 9.81 m/s^2 for the turn offset -->
  <property value="32.18503937007874" persistent="true">ap/g-fps2</property>
  <!-- FW_P_TC: pitch attitude time constant, s -->
  <property value="0.4" persistent="true">ap/pitch/tc-s</property>
  <!-- FW_PR_P: pitch rate proportional gain -->
  <property value="0.08" persistent="true">ap/pitch/kp</property>
  <!-- FW_PR_I: pitch rate integrator gain -->
  <property value="0.02" persistent="true">ap/pitch/ki</property>
  <!-- FW_PR_FF: pitch rate feed-forward gain -->
  <property value="0.5" persistent="true">ap/pitch/kff</property>
  <!-- FW_PR_IMAX: pitch integrator limit -->
  <property value="0.4" persistent="true">ap/pitch/imax</property>
  <!-- FW_P_RMAX_POS: 60 deg/s nose-up rate limit -->
  <property value="1.0471975511965976" persistent="true">ap/pitch/rmax-pos-rad_sec</property>
  <!-- FW_P_RMAX_NEG: 60 deg/s nose-down rate limit (magnitude) -->
  <property value="1.0471975511965976" persistent="true">ap/pitch/rmax-neg-rad_sec</property>
  <!-- FW_R_TC: roll attitude time constant, s -->
  <property value="0.4" persistent="true">ap/roll/tc-s</property>
  <!-- FW_RR_P: roll rate proportional gain -->
  <property value="0.05" persistent="true">ap/roll/kp</property>
  <!-- FW_RR_I: roll rate integrator gain -->
  <property value="0.01" persistent="true">ap/roll/ki</property>
  <!-- FW_RR_FF: roll rate feed-forward gain -->
  <property value="0.5" persistent="true">ap/roll/kff</property>
  <!-- FW_RR_IMAX: roll integrator limit -->
  <property value="0.2" persistent="true">ap/roll/imax</property>
  <!-- FW_R_RMAX: 70 deg/s roll rate limit -->
  <property value="1.2217304763960306" persistent="true">ap/roll/rmax-rad_sec</property>
  <!-- FW_YR_P: yaw rate proportional gain -->
  <property value="0.05" persistent="true">ap/yaw/kp</property>
  <!-- FW_YR_I: yaw rate integrator gain -->
  <property value="0.0" persistent="true">ap/yaw/ki</property>
  <!-- FW_YR_FF: yaw rate feed-forward gain -->
  <property value="0.3" persistent="true">ap/yaw/kff</property>
  <!-- FW_YR_IMAX: yaw integrator limit -->
  <property value="0.2" persistent="true">ap/yaw/imax</property>
  <!-- Roll-rate integrator state (cleared on every reset) -->
  <property value="0">ap/roll/integral</property>
  <!-- Pitch-rate integrator state (cleared on every reset) -->
  <property value="0">ap/pitch/integral</property>
  <!-- Yaw-rate integrator state (cleared on every reset) -->
  <property value="0">ap/yaw/integral</property>
  <!-- 1 in wind (set from Python with the wind): the scaler then takes the airspeed, not |[u, v, w]| -->
  <property value="0">ap/in-wind</property>

  <!-- The velocity relative to the air, body axes: Propagate's [u, v, w] less the winds model's total
       wind (the air of this frame, north-east-down; the winds model runs before the systems) turned
       into the body frame at Propagate's attitude; computed only in wind, where the airspeed is not
       |[u, v, w]|. The total, not the wind properties: run_ic overwrites those with the initial
       condition's wind, while the winds model, held over run_ic, keeps the frame's air. -->
  <channel name="air" execute="ap/in-wind">
    <fcs_function name="ap/air-u-fps">
      <description>u_r = u - (cos theta cos psi w_n + cos theta sin psi w_e - sin theta w_d), ft/s</description>
      <function>
        <difference>
          <property>velocities/u-fps</property>
          <sum>
            <product> <cos> <property>attitude/theta-rad</property> </cos> <cos> <property>attitude/psi-rad</property> </cos> <property>atmosphere/total-wind-north-fps</property> </product>
            <product> <cos> <property>attitude/theta-rad</property> </cos> <sin> <property>attitude/psi-rad</property> </sin> <property>atmosphere/total-wind-east-fps</property> </product>
            <product> <value>-1</value> <sin> <property>attitude/theta-rad</property> </sin> <property>atmosphere/total-wind-down-fps</property> </product>
          </sum>
        </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/air-v-fps">
      <description>v_r = v - ((sin phi sin theta cos psi - cos phi sin psi) w_n + (sin phi sin theta sin psi + cos phi cos psi) w_e + sin phi cos theta w_d), ft/s</description>
      <function>
        <difference>
          <property>velocities/v-fps</property>
          <sum>
            <product> <difference> <product> <sin> <property>attitude/phi-rad</property> </sin> <sin> <property>attitude/theta-rad</property> </sin> <cos> <property>attitude/psi-rad</property> </cos> </product> <product> <cos> <property>attitude/phi-rad</property> </cos> <sin> <property>attitude/psi-rad</property> </sin> </product> </difference> <property>atmosphere/total-wind-north-fps</property> </product>
            <product> <sum> <product> <sin> <property>attitude/phi-rad</property> </sin> <sin> <property>attitude/theta-rad</property> </sin> <sin> <property>attitude/psi-rad</property> </sin> </product> <product> <cos> <property>attitude/phi-rad</property> </cos> <cos> <property>attitude/psi-rad</property> </cos> </product> </sum> <property>atmosphere/total-wind-east-fps</property> </product>
            <product> <sin> <property>attitude/phi-rad</property> </sin> <cos> <property>attitude/theta-rad</property> </cos> <property>atmosphere/total-wind-down-fps</property> </product>
          </sum>
        </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/air-w-fps">
      <description>w_r = w - ((cos phi sin theta cos psi + sin phi sin psi) w_n + (cos phi sin theta sin psi - sin phi cos psi) w_e + cos phi cos theta w_d), ft/s</description>
      <function>
        <difference>
          <property>velocities/w-fps</property>
          <sum>
            <product> <sum> <product> <cos> <property>attitude/phi-rad</property> </cos> <sin> <property>attitude/theta-rad</property> </sin> <cos> <property>attitude/psi-rad</property> </cos> </product> <product> <sin> <property>attitude/phi-rad</property> </sin> <sin> <property>attitude/psi-rad</property> </sin> </product> </sum> <property>atmosphere/total-wind-north-fps</property> </product>
            <product> <difference> <product> <cos> <property>attitude/phi-rad</property> </cos> <sin> <property>attitude/theta-rad</property> </sin> <sin> <property>attitude/psi-rad</property> </sin> </product> <product> <sin> <property>attitude/phi-rad</property> </sin> <cos> <property>attitude/psi-rad</property> </cos> </product> </difference> <property>atmosphere/total-wind-east-fps</property> </product>
            <product> <cos> <property>attitude/phi-rad</property> </cos> <cos> <property>attitude/theta-rad</property> </cos> <property>atmosphere/total-wind-down-fps</property> </product>
          </sum>
        </difference>
      </function>
    </fcs_function>
  </channel>

  <channel name="airspeed-scaler" execute="ap/attitude-hold">
    <fcs_function name="ap/airspeed-constrained-fps">
      <description>max(V_a, V_min): the airspeed from Propagate's body velocities, current in this frame (in calm air |[u, v, w]|)</description>
      <function>
        <max>
          <ifthen>
            <property>ap/in-wind</property>
            <sqrt> <sum> <product> <property>ap/air-u-fps</property> <property>ap/air-u-fps</property> </product> <product> <property>ap/air-v-fps</property> <property>ap/air-v-fps</property> </product> <product> <property>ap/air-w-fps</property> <property>ap/air-w-fps</property> </product> </sum> </sqrt>
            <sqrt> <sum> <product> <property>velocities/u-fps</property> <property>velocities/u-fps</property> </product> <product> <property>velocities/v-fps</property> <property>velocities/v-fps</property> </product> <product> <property>velocities/w-fps</property> <property>velocities/w-fps</property> </product> </sum> </sqrt>
          </ifthen>
          <property>ap/airspeed-min-fps</property>
        </max>
      </function>
    </fcs_function>
    <fcs_function name="ap/scaler">
      <description>Airspeed scaler V_trim / max(V, V_min)</description>
      <function>
        <quotient> <property>ap/airspeed-trim-fps</property> <property>ap/airspeed-constrained-fps</property> </quotient>
      </function>
    </fcs_function>
  </channel>

  <channel name="roll" execute="ap/attitude-hold">
    <fcs_function name="ap/roll/p-sp-rad_sec">
      <description>p_sp = phi_dot_sp - sin(theta) psi_dot_sp = phi_dot_sp (psi_dot_sp = 0), phi_dot_sp = (phi_sp - phi) / r_Tc clamped to +-r_rmax</description>
      <function>
        <min> <max> <quotient> <difference> <property>ap/phi-cmd-rad</property> <property>attitude/phi-rad</property> </difference> <property>ap/roll/tc-s</property> </quotient> <product> <value>-1</value> <property>ap/roll/rmax-rad_sec</property> </product> </max> <property>ap/roll/rmax-rad_sec</property> </min>
      </function>
    </fcs_function>
    <fcs_function name="ap/roll/rate-error-rad_sec">
      <description>Body-rate error e = p_sp - p</description>
      <function>
        <difference> <property>ap/roll/p-sp-rad_sec</property> <property>velocities/p-rad_sec</property> </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/roll/integrator">
      <description>Integrator I += k_i e dt scaler, frozen in the direction of saturation (anti-windup on the last unclipped output)</description>
      <function>
        <sum> <property>ap/roll/integral</property> <ifthen> <gt> <property>ap/roll/output-unclipped</property> <value>1</value> </gt> <min> <product> <property>ap/roll/ki</property> <property>ap/roll/rate-error-rad_sec</property> <property>simulation/channel-dt</property> <property>ap/scaler</property> </product> <value>0</value> </min> <ifthen> <lt> <property>ap/roll/output-unclipped</property> <value>-1</value> </lt> <max> <product> <property>ap/roll/ki</property> <property>ap/roll/rate-error-rad_sec</property> <property>simulation/channel-dt</property> <property>ap/scaler</property> </product> <value>0</value> </max> <product> <property>ap/roll/ki</property> <property>ap/roll/rate-error-rad_sec</property> <property>simulation/channel-dt</property> <property>ap/scaler</property> </product> </ifthen> </ifthen> </sum>
      </function>
      <output>ap/roll/integral</output>
    </fcs_function>
    <fcs_function name="ap/roll/output-unclipped">
      <description>u = k_ff scaler rate_sp + k_p scaler^2 e + clamp(I, +-IMAX)</description>
      <function>
        <sum> <product> <property>ap/roll/kff</property> <property>ap/scaler</property> <property>ap/roll/p-sp-rad_sec</property> </product> <product> <property>ap/roll/kp</property> <property>ap/scaler</property> <property>ap/scaler</property> <property>ap/roll/rate-error-rad_sec</property> </product> <min> <max> <property>ap/roll/integral</property> <product> <value>-1</value> <property>ap/roll/imax</property> </product> </max> <property>ap/roll/imax</property> </min> </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/roll/aileron">
      <description>delta_a = +u_roll, the output clipped to [-1, 1] (book sign: C_l_delta_a &gt; 0)</description>
      <function>
        <min> <max> <property>ap/roll/output-unclipped</property> <value>-1</value> </max> <value>1</value> </min>
      </function>
      <output>fcs/delta-a-rad</output>
    </fcs_function>
  </channel>

  <channel name="pitch" execute="ap/attitude-hold">
    <fcs_function name="ap/pitch/theta-dot-sp-rad_sec">
      <description>theta_dot_sp = (theta_sp - theta) / p_Tc, clamped to [-p_rmax_neg, p_rmax_pos]</description>
      <function>
        <min> <max> <quotient> <difference> <property>ap/theta-cmd-rad</property> <property>attitude/theta-rad</property> </difference> <property>ap/pitch/tc-s</property> </quotient> <product> <value>-1</value> <property>ap/pitch/rmax-neg-rad_sec</property> </product> </max> <property>ap/pitch/rmax-pos-rad_sec</property> </min>
      </function>
    </fcs_function>
    <fcs_function name="ap/pitch/cos-phi-constrained">
      <description>C = max(|cos(phi)|, cos(80 deg)): the roll is clamped to +-80 deg, or to [100, 180] deg
        when inverted, before the turn offset (PX4's constrained_roll, folded into one cosine)</description>
      <function>
        <max> <abs> <cos> <property>attitude/phi-rad</property> </cos> </abs> <value>0.17364817766693041</value> </max>
      </function>
    </fcs_function>
    <fcs_function name="ap/pitch/q-sp-rad_sec">
      <description>q_sp = cos(phi) theta_dot_sp + turn offset (psi_dot_sp = 0); the turn offset
        |g / V tan(phi_c) sin(phi_c)| = (g / V) (1 - C^2) / C, negated when inverted (cos(phi) &lt; 0)</description>
      <function>
        <sum>
          <product> <cos> <property>attitude/phi-rad</property> </cos> <property>ap/pitch/theta-dot-sp-rad_sec</property> </product>
          <product>
            <sign> <cos> <property>attitude/phi-rad</property> </cos> </sign>
            <quotient> <property>ap/g-fps2</property> <property>ap/airspeed-constrained-fps</property> </quotient>
            <quotient>
              <difference> <value>1</value> <product> <property>ap/pitch/cos-phi-constrained</property> <property>ap/pitch/cos-phi-constrained</property> </product> </difference>
              <property>ap/pitch/cos-phi-constrained</property>
            </quotient>
          </product>
        </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/pitch/rate-error-rad_sec">
      <description>Body-rate error e = q_sp - q</description>
      <function>
        <difference> <property>ap/pitch/q-sp-rad_sec</property> <property>velocities/q-rad_sec</property> </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/pitch/integrator">
      <description>Integrator I += k_i e dt scaler, frozen in the direction of saturation (anti-windup on the last unclipped output)</description>
      <function>
        <sum> <property>ap/pitch/integral</property> <ifthen> <gt> <property>ap/pitch/output-unclipped</property> <value>1</value> </gt> <min> <product> <property>ap/pitch/ki</property> <property>ap/pitch/rate-error-rad_sec</property> <property>simulation/channel-dt</property> <property>ap/scaler</property> </product> <value>0</value> </min> <ifthen> <lt> <property>ap/pitch/output-unclipped</property> <value>-1</value> </lt> <max> <product> <property>ap/pitch/ki</property> <property>ap/pitch/rate-error-rad_sec</property> <property>simulation/channel-dt</property> <property>ap/scaler</property> </product> <value>0</value> </max> <product> <property>ap/pitch/ki</property> <property>ap/pitch/rate-error-rad_sec</property> <property>simulation/channel-dt</property> <property>ap/scaler</property> </product> </ifthen> </ifthen> </sum>
      </function>
      <output>ap/pitch/integral</output>
    </fcs_function>
    <fcs_function name="ap/pitch/output-unclipped">
      <description>u = k_ff scaler rate_sp + k_p scaler^2 e + clamp(I, +-IMAX)</description>
      <function>
        <sum> <product> <property>ap/pitch/kff</property> <property>ap/scaler</property> <property>ap/pitch/q-sp-rad_sec</property> </product> <product> <property>ap/pitch/kp</property> <property>ap/scaler</property> <property>ap/scaler</property> <property>ap/pitch/rate-error-rad_sec</property> </product> <min> <max> <property>ap/pitch/integral</property> <product> <value>-1</value> <property>ap/pitch/imax</property> </product> </max> <property>ap/pitch/imax</property> </min> </sum>
      </function>
    </fcs_function>
    <fcs_function name="ap/pitch/elevator">
      <description>delta_e = -u_pitch, the output clipped to [-1, 1] (book sign: C_m_delta_e &lt; 0)</description>
      <function>
        <product> <value>-1</value> <min> <max> <property>ap/pitch/output-unclipped</property> <value>-1</value> </max> <value>1</value> </min> </product>
      </function>
      <output>fcs/delta-e-rad</output>
    </fcs_function>
  </channel>

  <channel name="yaw" execute="ap/attitude-hold">
    <fcs_function name="ap/yaw/r-sp-rad_sec">
      <description>r_sp = -sin(phi) theta_dot_sp + cos(phi) cos(theta) psi_dot_sp, psi_dot_sp = 0</description>
      <function>
        <product> <value>-1</value> <sin> <property>attitude/phi-rad</property> </sin> <property>ap/pitch/theta-dot-sp-rad_sec</property> </product>
      </function>
    </fcs_function>
    <fcs_function name="ap/yaw/rate-error-rad_sec">
      <description>Body-rate error e = r_sp - r</description>
      <function>
        <difference> <property>ap/yaw/r-sp-rad_sec</property> <property>velocities/r-rad_sec</property> </difference>
      </function>
    </fcs_function>
    <fcs_function name="ap/yaw/integrator">
      <description>Integrator I += k_i e dt (zero with the paper's FW_YR_I = 0), frozen at saturation</description>
      <function>
        <sum> <property>ap/yaw/integral</property> <ifthen> <gt> <abs> <property>ap/yaw/output-unclipped</property> </abs> <value>1</value> </gt> <ifthen> <gt> <product> <property>ap/yaw/output-unclipped</property> <property>ap/yaw/rate-error-rad_sec</property> </product> <value>0</value> </gt> <value>0</value> <product> <property>ap/yaw/ki</property> <property>ap/yaw/rate-error-rad_sec</property> <property>simulation/channel-dt</property> </product> </ifthen> <product> <property>ap/yaw/ki</property> <property>ap/yaw/rate-error-rad_sec</property> <property>simulation/channel-dt</property> </product> </ifthen> </sum>
      </function>
      <output>ap/yaw/integral</output>
    </fcs_function>
    <fcs_function name="ap/yaw/output-unclipped">
      <description>u = (k_ff r_sp + k_p e + clamp(I, +-IMAX)) scaler^2</description>
      <function>
        <product> <sum> <product> <property>ap/yaw/kff</property> <property>ap/yaw/r-sp-rad_sec</property> </product> <product> <property>ap/yaw/kp</property> <property>ap/yaw/rate-error-rad_sec</property> </product> <min> <max> <property>ap/yaw/integral</property> <product> <value>-1</value> <property>ap/yaw/imax</property> </product> </max> <property>ap/yaw/imax</property> </min> </sum> <property>ap/scaler</property> <property>ap/scaler</property> </product>
      </function>
    </fcs_function>
    <fcs_function name="ap/yaw/rudder">
      <description>delta_r = -u_yaw, the output clipped to [-1, 1] (book sign: C_n_delta_r &lt; 0)</description>
      <function>
        <product> <value>-1</value> <min> <max> <property>ap/yaw/output-unclipped</property> <value>-1</value> </max> <value>1</value> </min> </product>
      </function>
      <output>fcs/delta-r-rad</output>
    </fcs_function>
  </channel>

  <channel name="throttle" execute="ap/attitude-hold">
    <fcs_function name="ap/throttle">
      <description>delta_t = throttle command, passed straight through, clipped to [0, 1]</description>
      <function>
        <min> <max> <property>ap/throttle-cmd-norm</property> <value>0</value> </max> <value>1</value> </min>
      </function>
      <output>fcs/delta-t-norm</output>
    </fcs_function>
  </channel>

</system>
