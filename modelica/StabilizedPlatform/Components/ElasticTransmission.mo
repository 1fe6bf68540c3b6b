within StabilizedPlatform.Components;
model ElasticTransmission "Gear with ratio, efficiency and output-side compliance"
  extends Interfaces.PartialTwoFlanges;
  parameter Real ratio(unit="1") = 1 "Speed ratio w(flange_a)/w(gear output); flange_a is the motor side";
  parameter Real eta(unit="1", min=0, max=1) = 1 "Efficiency of the gear mesh";
  parameter Real c(unit="N.m/rad", min=0) = 2.0e4 "Output-side torsional stiffness";
  parameter Real d(unit="N.m.s/rad", min=0) = 5.0 "Output-side torsional damping";
  Transmission gear(ratio=ratio, eta=eta) "Rigid gear";
  SpringDamper compliance(c=c, d=d) "Compliance between gear output and load";
equation
  connect(flange_a, gear.flange_a);
  connect(gear.flange_b, compliance.flange_a);
  connect(compliance.flange_b, flange_b);
end ElasticTransmission;
