within StabilizedPlatform.Components;
model EndStop "Mechanical end stops: stiff, damped contact (elastomer bumper) past either limit angle, engaged and released at events; it pushes, never pulls"
  extends Interfaces.PartialCompliant;
  parameter Real phi_min(unit="rad") = -0.0872664625997165 "Lower limit angle: contact while phi_rel < phi_min";
  parameter Real phi_max(unit="rad") = 0.0872664625997165 "Upper limit angle: contact while phi_rel > phi_max";
  parameter Real c(unit="N.m/rad", min=0) = 1e5 "Contact stiffness of a bumper";
  parameter Real d(unit="N.m.s/rad", min=0) = 200 "Contact damping of a bumper";
  Real w_rel(unit="rad/s") "Relative speed";
  Real tau_upper(unit="N.m") "Spring-damper torque of the upper bumper if it were in contact";
  Real tau_lower(unit="N.m") "Spring-damper torque of the lower bumper if it were in contact";
equation
  w_rel = der(phi_rel);
  tau_upper = c*(phi_rel - phi_max) + d*w_rel;
  tau_lower = c*(phi_rel - phi_min) + d*w_rel;
  // contact past the limit, and only while the bumper pushes (the damping would pull on release)
  tau = if phi_rel > phi_max and tau_upper > 0 then tau_upper
        elseif phi_rel < phi_min and tau_lower < 0 then tau_lower
        else 0;
end EndStop;
