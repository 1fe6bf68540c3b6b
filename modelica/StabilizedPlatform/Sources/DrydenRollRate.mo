within StabilizedPlatform.Sources;
model DrydenRollRate "Dryden roll-gust filter (MIL-F-8785C): H_p = sigma_w*sqrt(0.8/V)*(pi/(4b))^(1/6)/(L_w^(1/3)*(1 + 4b/(pi V) s))"
  parameter Real sigma_w(unit="m/s", min=0) = 1 "Vertical turbulence intensity";
  parameter Real L_w(unit="m", min=0) = 300 "Vertical turbulence scale length";
  parameter Real V(unit="m/s", min=0) = 65 "True airspeed";
  parameter Real b(unit="m", min=0) = 15.88 "Wingspan";
  parameter Real h_noise(unit="s", min=0) = 0.001 "Hold time of the noise input";
  parameter Real T(unit="s") = 4*b/(3.14159265358979*V) "Filter time constant";
  parameter Real K(unit="s-0.5") = sigma_w*sqrt(0.8/V)*(3.14159265358979/(4*b))^(1/6)/L_w^(1/3) "Filter gain";
  Interfaces.RealInput n(unit="1") "Unit white-noise samples held over h_noise";
  Interfaces.RealOutput y(unit="rad/s") "Gust roll rate p_g";
  Real x(unit="rad/s", start=0) "Filter state";
equation
  T*der(x) = -x + K*sqrt(3.14159265358979/h_noise)*n;
  y = x;
end DrydenRollRate;
