within StabilizedPlatform.Components;
model BearingFriction "Bearing friction: viscous plus smoothed Coulomb/Stribeck, continuous in the relative speed"
  extends Interfaces.PartialCompliant;
  parameter Real d(unit="N.m.s/rad", min=0) = 0.5 "Viscous friction coefficient";
  parameter Real tau_c(unit="N.m", min=0) = 0.3 "Coulomb friction torque";
  parameter Real tau_s(unit="N.m", min=0) = 0.4 "Break-away torque (peak of the Stribeck curve)";
  parameter Real w_s(unit="rad/s", min=0) = 0.01 "Stribeck speed";
  parameter Real w_eps(unit="rad/s", min=0) = 0.002 "Smoothing speed of the Coulomb term (tanh)";
  Real w_rel(unit="rad/s") "Relative speed flange_b - flange_a";
equation
  w_rel = der(phi_rel);
  tau = d*w_rel + (tau_c + (tau_s - tau_c)*exp(-(w_rel/w_s)^2))*tanh(w_rel/w_eps);
end BearingFriction;
