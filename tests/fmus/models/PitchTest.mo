within;
package PitchTest "Acausal pitch axis for compiler tests: motor, inertia, friction, imbalance, accelerometer"
  constant Real g = 9.80665 "Standard gravity";
  connector Flange "Rotational flange"
    Real phi(unit="rad") "Absolute rotation angle";
    flow Real tau(unit="N.m") "Cut torque";
  end Flange;
  connector Pin "Electrical pin"
    Real v(unit="V") "Potential";
    flow Real i(unit="A") "Current into the pin";
  end Pin;
  connector RealInput = input Real "Signal input";
  connector RealOutput = output Real "Signal output";
  model Ground "Electrical ground"
    Pin p;
  equation
    p.v = 0;
  end Ground;
  model VoltageSource "Ideal voltage source driven by a signal"
    Pin p;
    Pin n;
    RealInput v_in(unit="V") "Commanded voltage";
  equation
    p.v - n.v = v_in;
    p.i + n.i = 0;
  end VoltageSource;
  model Motor "DC torque motor with armature inductance"
    parameter Real R(unit="Ohm", min=0) = 2.0 "Armature resistance";
    parameter Real L(unit="H", min=0) = 0.004 "Armature inductance";
    parameter Real k(unit="N.m/A") = 1.2 "Torque and back-EMF constant";
    Pin p;
    Pin n;
    Flange flange;
    Real i(unit="A", start=0, fixed=true) "Armature current";
    Real w(unit="rad/s") "Rotor speed";
    Real tau(unit="N.m") "Electromagnetic torque";
  equation
    p.i = i;
    p.i + n.i = 0;
    w = der(flange.phi);
    L*der(i) = p.v - n.v - R*i - k*w;
    tau = k*i;
    flange.tau = -tau;
  end Motor;
  model Frame "Pitch frame inertia with bearing friction and mass imbalance"
    parameter Real J(unit="kg.m2", min=0) = 0.8 "Inertia about the pitch axis";
    parameter Real d(unit="N.m.s/rad", min=0) = 0.05 "Viscous friction";
    parameter Real tc(unit="N.m", min=0) = 0.3 "Coulomb friction torque";
    parameter Real ws(unit="rad/s", min=0) = 0.01 "Coulomb smoothing speed";
    parameter Real m(unit="kg", min=0) = 40 "Suspended mass";
    parameter Real l(unit="m") = 0.002 "Offset of the centre of gravity from the axis";
    parameter Real phi0(unit="rad") = 0.0873 "Initial frame angle";
    Flange flange;
    RealInput tau_d(unit="N.m") "Disturbance torque";
    Real phi(unit="rad", start=phi0, fixed=true) "Frame angle";
    Real w(unit="rad/s", start=0, fixed=true) "Frame rate";
    Real tau_f(unit="N.m") "Friction torque";
    Real tau_g(unit="N.m") "Imbalance torque";
  equation
    phi = flange.phi;
    w = der(phi);
    tau_f = d*w + tc*tanh(w/ws);
    tau_g = m*g*l*sin(phi);
    J*der(w) = flange.tau - tau_f - tau_g + tau_d;
  end Frame;
  model Accelerometer "Specific force on the frame at a lever arm r"
    parameter Real r(unit="m") = 0.15 "Lever arm from the pitch axis";
    Flange flange;
    RealOutput f(unit="m/s2") "Specific force along the frame x axis";
    Real w(unit="rad/s") "Rate";
  equation
    flange.tau = 0;
    w = der(flange.phi);
    f = g*sin(flange.phi) + r*der(w);
  end Accelerometer;
  model Axis "Pitch axis: voltage → motor → frame, disturbance torque, accelerometer"
    Motor motor;
    Frame frame;
    VoltageSource source;
    Ground ground;
    Accelerometer acc;
    RealInput V(unit="V") "Motor voltage";
    RealInput tau_d(unit="N.m") "Disturbance torque";
    RealOutput f(unit="m/s2") "Accelerometer reading";
    RealOutput angle(unit="rad") "Frame angle";
  equation
    connect(V, source.v_in);
    connect(source.p, motor.p);
    connect(source.n, motor.n);
    connect(source.n, ground.p);
    connect(motor.flange, frame.flange);
    connect(frame.flange, acc.flange);
    connect(tau_d, frame.tau_d);
    connect(acc.f, f);
    angle = frame.phi;
  annotation(experiment(StartTime=0, StopTime=2, Tolerance=1e-8, Interval=0.001));
  end Axis;
end PitchTest;
