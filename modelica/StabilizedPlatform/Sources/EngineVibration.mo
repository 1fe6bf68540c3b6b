within StabilizedPlatform.Sources;
model EngineVibration "Propeller/engine vibration on one axis: blade-passage harmonics plus band-limited random vibration"
  parameter Integer blades = 3 "Number of propeller blades";
  parameter Real rpm(unit="1/min", min=0) = 1900 "Propeller speed";
  parameter Real f1(unit="Hz") = blades*rpm/60 "Blade-passage frequency";
  parameter Real A1(unit="m/s2") = 0.2 "Acceleration amplitude at f1";
  parameter Real A2(unit="m/s2") = 0.1 "Acceleration amplitude at 2 f1";
  parameter Real A3(unit="m/s2") = 0.05 "Acceleration amplitude at 3 f1";
  parameter Real ph1(unit="rad") = 0 "Phase at f1";
  parameter Real ph2(unit="rad") = 0 "Phase at 2 f1";
  parameter Real ph3(unit="rad") = 0 "Phase at 3 f1";
  parameter Real sigma_bb(unit="m/s2", min=0) = 0.1 "Standard deviation of the broadband random vibration";
  parameter Real f_bb(unit="Hz", min=0) = 40 "Centre frequency of the broadband band-pass";
  parameter Real z_bb(unit="1", min=0) = 0.7 "Damping ratio of the broadband band-pass";
  parameter Real h_noise(unit="s", min=0) = 0.001 "Hold time of the noise input";
  parameter Real w_bb(unit="rad/s") = 2*3.14159265358979*f_bb "Centre angular frequency of the band-pass";
  parameter Real G(unit="m/s2.s0.5") = sigma_bb/sqrt(z_bb*w_bb) "Band-pass gain giving std sigma_bb for unit-intensity white noise";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples held over h_noise";
  Interfaces.RealOutput a(unit="m/s2") "Vibration acceleration";
  Real x1(unit="s1.5", start=0) "Band-pass state";
  Real x2(unit="s0.5", start=0) "Band-pass state der(x1)";
  Real a_bb(unit="m/s2") "Broadband part";
equation
  der(x1) = x2;
  der(x2) = -w_bb^2*x1 - 2*z_bb*w_bb*x2 + n/sqrt(h_noise);
  a_bb = G*2*z_bb*w_bb*x2;
  a = A1*sin(2*3.14159265358979*f1*time + ph1) + A2*sin(4*3.14159265358979*f1*time + ph2)
    + A3*sin(6*3.14159265358979*f1*time + ph3) + a_bb;
end EngineVibration;
