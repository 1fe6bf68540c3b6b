within StabilizedPlatform.Components;
model GimbalFrame "Planar gimbal frame with mass imbalance on a moving base (one rotational degree of freedom, absolute angle and rate as states)"
  parameter Real J(unit="kg.m2", min=0) = 2.0 "Moment of inertia of frame, payload and motor rotor about the gimbal axis";
  parameter Real m(unit="kg", min=0) = 50 "Mass of frame and payload";
  parameter Real x_cg(unit="m") = 0 "Centre-of-gravity offset from the axis along the frame x axis (forward)";
  parameter Real z_cg(unit="m") = 0.001 "Centre-of-gravity offset from the axis along the frame z axis (down; > 0 pendulous)";
  parameter Real g(unit="m/s2") = 9.80665 "Gravitational acceleration";
  parameter Real phi0(unit="rad") = 0 "Initial gimbal angle (relative to the base)";
  parameter Real w0(unit="rad/s") = 0 "Initial gimbal rate (relative to the base)";
  Interfaces.Flange_a flange "Drive flange; its angle is the absolute attitude angle of the frame (the base side moves with theta_b)";
  Interfaces.RealInput theta_b(unit="rad") "Base attitude angle about the gimbal axis";
  Interfaces.RealInput w_b(unit="rad/s") "Base angular rate about the gimbal axis";
  Interfaces.RealInput ax_b(unit="m/s2") "Acceleration of the gimbal centre along the base x axis (gravity excluded)";
  Interfaces.RealInput az_b(unit="m/s2") "Acceleration of the gimbal centre along the base z axis (down, gravity excluded)";
  Interfaces.RealInput tau_ext(unit="N.m") "External torque on the frame about the gimbal axis";
  Interfaces.RealOutput theta(unit="rad") "Absolute attitude angle of the frame (base angle + gimbal angle)";
  Interfaces.RealOutput w(unit="rad/s") "Absolute angular rate of the frame";
  Interfaces.RealOutput dw(unit="rad/s2") "Absolute angular acceleration of the frame";
  Interfaces.RealOutput fx(unit="m/s2") "Specific force of the gimbal centre, frame x axis";
  Interfaces.RealOutput fz(unit="m/s2") "Specific force of the gimbal centre, frame z axis";
  Real phi(unit="rad") "Gimbal angle (frame relative to base)";
  Real w_rel(unit="rad/s") "Gimbal rate (frame relative to base)";
  Real ax(unit="m/s2") "Acceleration of the gimbal centre, frame x axis";
  Real az(unit="m/s2") "Acceleration of the gimbal centre, frame z axis";
  Real tau_g(unit="N.m") "Gravity torque of the mass imbalance";
  Real tau_a(unit="N.m") "Inertial torque of the mass imbalance under base acceleration";
initial equation
  // the start is given relative to the base, whose attitude is an input
  theta = theta_b + phi0;
  w = w_b + w0;
equation
  theta = flange.phi;
  w = der(theta);
  dw = der(w);
  J*dw = flange.tau + tau_g + tau_a + tau_ext;
  phi = theta - theta_b;
  w_rel = w - w_b;
  ax = cos(phi)*ax_b - sin(phi)*az_b;
  az = sin(phi)*ax_b + cos(phi)*az_b;
  fx = ax + g*sin(theta);
  fz = az - g*cos(theta);
  tau_g = -m*g*(z_cg*sin(theta) + x_cg*cos(theta));
  tau_a = -m*(z_cg*ax - x_cg*az);
end GimbalFrame;
