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
  connector Flange "Rotational flange"
    Real phi(unit = "rad") "Absolute angle";
    flow Real tau(unit = "N.m") "Torque into the component";
  end Flange;

  model Position "A flange held at a given angle"
    Real phi_ref(unit = "rad");
    Flange flange;
  equation
    flange.phi = phi_ref;
  end Position;

  model SpringDamper "Torque from the relative angle and its rate: der() of a difference of flange angles"
    parameter Real c(unit = "N.m/rad") = 1;
    parameter Real d(unit = "N.m.s/rad") = 1;
    Flange flange_a;
    Flange flange_b;
    Real phi_rel(unit = "rad");
    Real w_rel(unit = "rad/s");
    Real tau(unit = "N.m");
  equation
    phi_rel = flange_b.phi - flange_a.phi;
    w_rel = der(phi_rel);
    tau = c * phi_rel + d * w_rel;
    flange_b.tau = tau;
    flange_a.tau = -tau;
  end SpringDamper;

  model Inertia "Absolute angle and rate"
    parameter Real J(unit = "kg.m2") = 1;
    Flange flange;
    Real phi(unit = "rad", start = 0, fixed = true);
    Real w(unit = "rad/s", start = 0, fixed = true);
  equation
    phi = flange.phi;
    w = der(phi);
    J * der(w) = flange.tau;
  end Inertia;

  model MovingBase "a frame coupled to a base whose angle is an input: the coupling differentiates the base angle"
    input Real theta_b(unit = "rad") "Absolute angle of the base";
    Position base;
    SpringDamper coupling(c = 8, d = 2);
    Inertia frame(J = 0.5);
    output Real phi(unit = "rad") "Frame angle relative to the base";
  equation
    base.phi_ref = theta_b;
    connect(base.flange, coupling.flange_a);
    connect(coupling.flange_b, frame.flange);
    phi = frame.phi - theta_b;
  end MovingBase;
end InputDerivatives;
