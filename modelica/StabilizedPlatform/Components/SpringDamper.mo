within StabilizedPlatform.Components;
model SpringDamper "Linear torsional spring and damper in parallel (transmission or shaft compliance)"
  extends Interfaces.PartialCompliant;
  parameter Real c(unit="N.m/rad", min=0) = 2.0e4 "Torsional stiffness";
  parameter Real d(unit="N.m.s/rad", min=0) = 5.0 "Torsional damping";
  parameter Real phi_rel0(unit="rad") = 0 "Unstretched relative angle";
  Real w_rel(unit="rad/s") "Relative speed";
equation
  w_rel = der(phi_rel);
  tau = c*(phi_rel - phi_rel0) + d*w_rel;
end SpringDamper;
