package InputDerivatives "der() of top-level inputs: companion inputs der(u)"
  model Tracking "x follows u through der(u); z is a first-order lag of der(u)"
    parameter Real a(unit = "1/s") = 3 "Bandwidth of the lag";
    input Real u "Any signal";
    Real x(start = 0, fixed = true) "Integral of der(u): u - u(0)";
    Real z(start = 0, fixed = true) "Lag of der(u)";
    output Real e "u - x";
    output Real w "der(u) read back";
  equation
    der(x) = der(u);
    der(z) = a * (der(u) - z);
    e = u - x;
    w = der(u);
  end Tracking;

  model FrameRate "a frame's rate from its absolute angle: the angle is an input, the rate der() of it"
    parameter Real J(unit = "kg.m2") = 0.5 "Inertia";
    parameter Real d(unit = "N.m.s/rad") = 2 "Damping to the base";
    input Real phiBase(unit = "rad") "Absolute angle of the base";
    Real w(start = 0, fixed = true, unit = "rad/s") "Absolute rate of the frame";
  equation
    J * der(w) = d * (der(phiBase) - w);
  end FrameRate;
end InputDerivatives;
