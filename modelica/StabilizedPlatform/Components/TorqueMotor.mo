within StabilizedPlatform.Components;
model TorqueMotor "DC torque motor: armature resistance and inductance, torque constant, back EMF"
  extends Interfaces.PartialOnePort;
  parameter Real R(unit="Ohm", min=0) = 4.0 "Armature (winding) resistance";
  parameter Real L(unit="H", min=0) = 0.004 "Armature inductance";
  parameter Real k_t(unit="N.m/A", min=0) = 1.2 "Torque constant";
  parameter Real k_e(unit="V.s/rad", min=0) = k_t "Back-EMF constant (equal to k_t in SI units for a loss-free converter)";
  parameter Real i_start(unit="A") = 0 "Initial armature current";
  Interfaces.Flange_b flange "Rotor flange";
  Interfaces.Flange_a support "Stator flange (housing, fixed to the carrying body)";
  Real phi_rel(unit="rad") "Rotor angle relative to the stator";
  Real w(unit="rad/s") "Rotor speed relative to the stator";
  Real e(unit="V") "Back EMF";
  Real tau(unit="N.m") "Electromagnetic torque on the rotor";
initial equation
  i = i_start;
equation
  phi_rel = flange.phi - support.phi;
  w = der(phi_rel);
  e = k_e*w;
  L*der(i) = v - R*i - e;
  tau = k_t*i;
  flange.tau = -tau;
  support.tau = tau;
end TorqueMotor;
