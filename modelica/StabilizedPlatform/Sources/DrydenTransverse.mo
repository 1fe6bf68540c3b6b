within StabilizedPlatform.Sources;
model DrydenTransverse "Dryden shaping filter H_v,w = sigma*sqrt(L/(pi V))(1 + sqrt(3)(L/V) s)/(1 + (L/V) s)^2"
  parameter Real sigma(unit="m/s", min=0) = 1 "Turbulence intensity (standard deviation of the output)";
  parameter Real L(unit="m", min=0) = 300 "Turbulence scale length";
  parameter Real V(unit="m/s", min=0) = 65 "True airspeed";
  parameter Real h_noise(unit="s", min=0) = 0.001 "Hold time of the noise input";
  parameter Real T(unit="s") = L/V "Filter time constant";
  parameter Real K(unit="m/s.s0.5") = sigma*sqrt(L/(3.14159265358979*V)) "Filter gain";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples held over h_noise";
  Interfaces.RealOutput y(unit="m/s") "Gust velocity";
  Real x1(unit="s0.5", start=0) "Filter state: white noise through 1/(1 + T s)^2";
  Real x2(unit="s-0.5", start=0) "Filter state: der(x1)";
equation
  der(x1) = x2;
  T*T*der(x2) = -x1 - 2*T*x2 + sqrt(3.14159265358979/h_noise)*n;
  y = K*(x1 + sqrt(3)*T*x2);
end DrydenTransverse;
