within StabilizedPlatform.Components;
model Transmission "Rigid gear: speed ratio and efficiency (mesh loss proportional to the transmitted torque)"
  extends Interfaces.PartialTwoFlanges;
  parameter Real ratio(unit="1") = 1 "Speed ratio w(flange_a)/w(flange_b); flange_a is the motor side";
  parameter Real eta(unit="1", min=0, max=1) = 1 "Efficiency of the gear mesh";
  parameter Real w_eps(unit="rad/s", min=0) = 0.002 "Speed below which the loss torque is smoothed to zero";
  Real w_b(unit="rad/s") "Speed of the load flange";
  Real tau_loss(unit="N.m") "Mesh-loss torque at the load flange";
equation
  flange_a.phi = ratio*flange_b.phi;
  w_b = der(flange_b.phi);
  tau_loss = (1 - eta)*ratio*noEvent(abs(flange_a.tau))*tanh(w_b/w_eps);
  flange_b.tau = -ratio*flange_a.tau + tau_loss;
end Transmission;
