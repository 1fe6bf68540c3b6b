within StabilizedPlatform.Components;
model BearingFriction "Bearing friction: viscous plus Coulomb/Stribeck with a true stuck state (modes switched by events), or the smoothed continuous model"
  extends Interfaces.PartialCompliant;
  parameter Real d(unit="N.m.s/rad", min=0) = 0.5 "Viscous friction coefficient";
  parameter Real tau_c(unit="N.m", min=0) = 0.3 "Coulomb friction torque";
  parameter Real tau_s(unit="N.m", min=0) = 0.4 "Static friction = break-away torque (peak of the Stribeck curve)";
  parameter Real w_s(unit="rad/s", min=0) = 0.01 "Stribeck speed";
  parameter Real c_st(unit="N.m/rad", min=0) = 1e5 "Stiffness of the stuck bearing (presliding: break-away after tau_s/c_st = 4 urad)";
  parameter Real d_st(unit="N.m.s/rad", min=0) = 2000 "Damping of the stuck bearing (overdamped: a load step below tau_s does not break it away by overshoot)";
  parameter Boolean stickSlip = true "= false: the continuous model, Coulomb/Stribeck smoothed by tanh(w_rel/w_eps) (no events, no stuck state)";
  parameter Real w_eps(unit="rad/s", min=0) = 0.002 "Smoothing speed of the Coulomb term (stickSlip = false only)";
  Real w_rel(unit="rad/s") "Relative speed flange_b - flange_a";
  Real tau_st(unit="N.m") "Torque of the stuck bearing: presliding spring and damper about the angle where it stuck";
  discrete Real phi_st(unit="rad", start=0, fixed=true) "Relative angle at which the bearing last stuck";
  discrete Integer mode(start=0, fixed=true) "Friction mode: 0 stuck, +1 sliding forward, -1 sliding backward";
equation
  w_rel = der(phi_rel);
  tau_st = c_st*(phi_rel - phi_st) + d_st*w_rel;
  tau = if not stickSlip then d*w_rel + (tau_c + (tau_s - tau_c)*exp(-(w_rel/w_s)^2))*tanh(w_rel/w_eps)
        elseif mode == 0 then tau_st
        else d*w_rel + mode*(tau_c + (tau_s - tau_c)*exp(-(w_rel/w_s)^2));
  // Stuck while the held torque stays below tau_s; sliding (in the direction of that torque) until
  // the speed reverses, then stuck again where it stopped. With tau_s = 0 it never sticks.
  when initial() then
    mode = if w_rel > 0 then 1 elseif w_rel < 0 then -1 elseif tau_st >= tau_s then 1 elseif tau_st <= -tau_s then -1 else 0;
    phi_st = phi_rel;
  elsewhen stickSlip and pre(mode) == 0 and (tau_st >= tau_s or tau_st <= -tau_s) then
    mode = if tau_st > 0 then 1 else -1;
    phi_st = pre(phi_st);
  elsewhen stickSlip and pre(mode)*w_rel < 0 then
    mode = 0;
    phi_st = phi_rel;
  end when;
end BearingFriction;
