within;
package CsEvents "Compiler test models: events the Co-Simulation integrators locate (stiff models, input changes)"
  model Relay "Slow RC charged through a relay with hysteresis on a stiff sensing lag; sampled counter; time event"
    parameter Real tau_f(unit="s") = 1e-7 "Time constant of the sensing lag (makes the model stiff)";
    parameter Real T(unit="s") = 0.1 "Time constant of the RC";
    parameter Real on(unit="V") = 0.5 "Relay switches to -1 V when the sensed voltage rises above this";
    parameter Real off(unit="V") = -0.2 "Relay switches to +1 V when the sensed voltage falls below this";
    Real v(unit="V", start=0, fixed=true) "Capacitor voltage";
    Real y(unit="V", start=0, fixed=true) "Sensed capacitor voltage";
    Real boost(unit="V") "Extra supply after t = 0.37 s (a time event)";
    discrete Real s(unit="V", start=1, fixed=true) "Relay output";
    discrete Integer n(start=0, fixed=true) "Number of sample instants so far";
  equation
    boost = if time > 0.37 then 0.5 else 0;
    T*der(v) = s + boost - v;
    tau_f*der(y) = v - y;
    when y > on then
      s = -1;
    elsewhen y < off then
      s = 1;
    end when;
    when sample(0, 0.05) then
      n = pre(n) + 1;
    end when;
  end Relay;

  model Ball "Bouncing ball (reinit) whose height is watched through a stiff sensing lag"
    parameter Real tau_f(unit="s") = 1e-7 "Time constant of the sensing lag (makes the model stiff)";
    parameter Real e(unit="1") = 0.8 "Coefficient of restitution";
    parameter Real g(unit="m/s2") = 9.81 "Gravitational acceleration";
    Real h(unit="m", start=1, fixed=true) "Height";
    Real v(unit="m/s", start=0, fixed=true) "Vertical velocity";
    Real y(unit="m", start=1, fixed=true) "Sensed height";
  equation
    der(h) = v;
    der(v) = -g;
    tau_f*der(y) = h - y;
    when h < 0 then
      reinit(v, -e*pre(v));
    end when;
  end Ball;

  model InputWhen "A when on a relation of an input: it fires when the importer sets the input across"
    input Real u(unit="1", start=0) "Input set by the importer between steps";
    Real x(unit="s", start=0, fixed=true) "Time, integrated";
    discrete Integer n(start=0, fixed=true) "Number of rising crossings of u = 0.5";
  equation
    der(x) = 1;
    when u > 0.5 then
      n = pre(n) + 1;
    end when;
  end InputWhen;
  model StepAtPoint "A PI loop on a first-order plant whose reference steps at t = 0.1, a communication point"
    Real y(start = 0, fixed = true);
    Real x(start = 0, fixed = true);
    Real r = if time < 0.1 then 0 else 1;
    Real u;
  equation
    u = 2 * (r - y + x);
    der(x) = (r - y) / 0.5;
    0.2 * der(y) = 2 * u - y;
  end StepAtPoint;
end CsEvents;
