within;
package Loops "Compiler test models: index reduction, algebraic loops, arrays, traps, refusals"
  connector Flange
    Real phi(unit="rad");
    flow Real tau(unit="N.m");
  end Flange;
  connector RealInput = input Real;
  connector RealOutput = output Real;
  model Inertia
    parameter Real J(unit="kg.m2") = 1;
    Flange flange_a;
    Flange flange_b;
    Real phi(unit="rad", start=0);
    Real w(unit="rad/s", start=0);
  equation
    phi = flange_a.phi;
    phi = flange_b.phi;
    w = der(phi);
    J*der(w) = flange_a.tau + flange_b.tau;
  end Inertia;
  model IdealGear
    parameter Real ratio = 4 "flange_a.phi / flange_b.phi";
    Flange flange_a;
    Flange flange_b;
  equation
    flange_a.phi = ratio*flange_b.phi;
    0 = ratio*flange_a.tau + flange_b.tau;
  end IdealGear;
  model Damper "Damper to ground"
    parameter Real d = 0.5;
    Flange flange;
  equation
    flange.tau = d*der(flange.phi);
  end Damper;
  model TorqueSource
    Flange flange;
    RealInput tau;
  equation
    flange.tau = -tau;
  end TorqueSource;
  model Gear "Two inertias through an ideal gear: index reduction to one state pair"
    Inertia in1(J=0.2, phi(fixed=true), w(fixed=true));
    Inertia in2(J=1.5);
    IdealGear gear(ratio=4);
    Damper damper(d=0.8);
    TorqueSource src;
    RealInput tau "Input torque";
    RealOutput w2 "Output speed";
  equation
    connect(tau, src.tau);
    connect(src.flange, in1.flange_a);
    connect(in1.flange_b, gear.flange_a);
    connect(gear.flange_b, in2.flange_a);
    connect(in2.flange_b, damper.flange);
    w2 = in2.w;
  annotation(experiment(StartTime=0, StopTime=2, Tolerance=1e-8));
  end Gear;
  model LinearLoop "A linear algebraic loop of two unknowns"
    parameter Real k = 2;
    Real x(start=1, fixed=true);
    Real a;
    Real b;
  equation
    der(x) = -k*a;
    a + b = x;
    a - 2*b = sin(time);
  annotation(experiment(StartTime=0, StopTime=2, Tolerance=1e-8));
  end LinearLoop;
  model NonlinearLoop "z^3 + z = x + u: one real root, found by Newton"
    Real x(start=1, fixed=true);
    Real z(start=0.5);
    input Real u;
  equation
    der(x) = -z;
    z^3 + z = x + u;
  annotation(experiment(StartTime=0, StopTime=2, Tolerance=1e-8));
  end NonlinearLoop;
  model NoRoot "z^2 + 1 = x has no real root once x < 1: the FMU must report an error"
    Real x(start=3, fixed=true);
    Real z(start=1);
  equation
    der(x) = -1;
    z^2 + 1 = x;
  annotation(experiment(StartTime=0, StopTime=3));
  end NoRoot;
  model Arrays "Array parameters, for-equations and sum()"
    parameter Real a[3] = {1, 2, 3} "Decay rates";
    parameter Real x0 = 1 "Initial value of every state";
    Real x[3](each start=x0, each fixed=true);
    input Real u;
    output Real s "Sum of the states";
  equation
    for i in 1:3 loop
      der(x[i]) = -a[i]*x[i] + u;
    end for;
    s = sum(x);
  annotation(experiment(StartTime=0, StopTime=2, Tolerance=1e-8));
  end Arrays;
  model SignTrap "Coulomb friction written with if and sign: the front end's trap 1"
    parameter Real m = 1;
    parameter Real k = 4;
    parameter Real c = 0.5;
    Real x(start=1, fixed=true);
    Real v(start=0, fixed=true);
    Real f_if "Friction by if-expression";
    Real f_sign "Friction by sign()";
  equation
    der(x) = v;
    m*der(v) = -k*x - f_if/2 - f_sign/2;
    f_if = if v > 0 then c else -c;
    f_sign = c*sign(v);
  annotation(experiment(StartTime=0, StopTime=1, Tolerance=1e-8));
  end SignTrap;
  model NoEventTrap "SignTrap with noEvent on the relations: read as written at any state, the front end's trap 1 reaches them"
    parameter Real m = 1;
    parameter Real k = 4;
    parameter Real c = 0.5;
    Real x(start=1, fixed=true);
    Real v(start=0, fixed=true);
    Real f_if "Friction by if-expression";
    Real f_sign "Friction by sign()";
  equation
    der(x) = v;
    m*der(v) = -k*x - f_if/2 - f_sign/2;
    f_if = if noEvent(v > 0) then c else -c;
    f_sign = c*noEvent(sign(v));
  annotation(experiment(StartTime=0, StopTime=1, Tolerance=1e-8));
  end NoEventTrap;
  model InitSteady "Initial equations: start at rest on the input (x = u, v = 0)"
    parameter Real k = 3;
    parameter Real d = 0.7;
    Real x(start=0);
    Real v(start=0);
    input Real u(start=2);
  initial equation
    der(v) = 0;
    v = 0;
  equation
    der(x) = v;
    der(v) = -k*(x - u) - d*v;
  annotation(experiment(StartTime=0, StopTime=1));
  end InitSteady;
  model Pendulum "Two state sets with a pivot that moves: refused"
    parameter Real L = 1;
    Real x(start=1);
    Real y(start=0);
    Real vx;
    Real vy;
    Real F;
  equation
    der(x) = vx;
    der(y) = vy;
    der(vx) = -F*x;
    der(vy) = -F*y - 9.81;
    x^2 + y^2 = L^2;
  end Pendulum;
  model IntegerEvents "noEvent(integer()) of a time-varying expression defining a discrete variable: refused"
    Integer k;
    Real y;
  equation
    k = noEvent(integer(2*time));
    y = k;
  end IntegerEvents;
  model Bouncing "when/reinit"
    Real h(start=1, fixed=true);
    Real v(start=0, fixed=true);
  equation
    der(h) = v;
    der(v) = -9.81;
    when h < 0 then
      reinit(v, -0.8*pre(v));
    end when;
  end Bouncing;
  model Unbalanced "One equation short"
    Real x(start=1);
    Real y;
  equation
    der(x) = -x;
  end Unbalanced;
  model UnknownClass "Uses a class that does not exist"
    NoSuchClass thing;
    Real x(start=1);
  equation
    der(x) = -x;
  end UnknownClass;
  model InputDerivative "der(w) with w = der(phi) + wb needs der(wb): refused (the front end drops it)"
    input Real wb;
    Real phi(start=0);
    Real w(start=0);
  equation
    der(phi) = w - wb;
    der(w) = -phi;
  end InputDerivative;
  model Matrix2D "Flat names of 2-D arrays"
    parameter Real C[2, 2] = {{1, 0}, {0, 2}};
    Real x[2](each start=1, each fixed=true);
  equation
    der(x[1]) = -C[1, 1]*x[1] - C[1, 2]*x[2];
    der(x[2]) = -C[2, 1]*x[1] - C[2, 2]*x[2];
  end Matrix2D;
end Loops;
