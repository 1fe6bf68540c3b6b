// Specification chapter 3: operators and expressions.
package Ch03
  model Builtins "Integer and real built-in functions on constants"
    Real y;
  equation
    y = 2^3 + 7/2 - mod(7, 3) + rem(-7, 3) + div(-7, 2) + integer(2.7) + floor(-1.5) + ceil(1.2)
      + abs(-2) + sign(-3) + sqrt(16) + max(1, 2) + min(1, 2) + exp(0) + log(1) + log10(100);
  end Builtins;

  model Trig "Elementary functions of time"
    Real s;
    Real c;
    Real a;
    Real h;
  equation
    s = sin(time) * cos(2 * time) + tan(0.1 * time);
    c = asin(0.5 * sin(time)) + acos(0.5 * cos(time)) + atan(time);
    a = atan2(sin(2 * time), cos(2 * time));
    h = sinh(time) - cosh(time) + tanh(time);
  end Trig;

  model Decay "der() and precedence: der(x) = -2*x^2/2 + 1 - 1"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -2 * x ^ 2 / 2 + 1 - 1;
  end Decay;

  model IfExpression "if-expression of time, noEvent and a relation"
    Real x(start = 0, fixed = true);
    Real y;
  equation
    der(x) = if time < 0.5 then 1 else -1;
    y = noEvent(if time >= 0.25 and not time > 0.75 then 2 else 3);
  end IfExpression;

  model SmoothHomotopy "smooth() and homotopy() keep the actual expression"
    Real y;
  equation
    y = smooth(1, time ^ 2) + homotopy(actual = 2 * time, simplified = time);
  end SmoothHomotopy;

  model SteppingBuiltins "floor, integer, ceil, div, mod, rem, sign, abs of time: events where they jump"
    Real x(start = 0, fixed = true) "integral of a staircase: exact only with events at the steps";
    Real y1;
    Real y2;
    Real y3;
    Real y4;
    Real y5;
    Real y6;
    Real y7;
    Integer k;
  equation
    der(x) = floor(4 * time);
    y1 = floor(3 * time - 0.5) + ceil(2.5 * time);
    k = integer(-2.2 * time);
    y2 = div(7 * time - 3.5, 2);
    y3 = mod(5 * time, 1.3);
    y4 = rem(4 * time - 2, 0.7);
    y5 = sign(time - 0.4);
    y6 = abs(time - 0.6);
    y7 = noEvent(floor(4 * time)) + k;
  end SteppingBuiltins;

  model DerInput "der() of an input: the companion input der(u); Co-Simulation extrapolates u with it"
    input Real u(start = 0.5);
    Real x(start = 0, fixed = true);
    output Real y;
    output Real v;
  equation
    der(x) = der(u);
    y = u;
    v = 3 * der(u) + der(der(u));
  end DerInput;

  model BooleanArithmetic "Booleans are not numbers"
    Real y;
  equation
    y = true + 1; // invalid: needs a number
  end BooleanArithmetic;

  model AndOfReals "and needs Booleans"
    Boolean b;
    Real x = time;
  equation
    b = x and x; // invalid: needs a Boolean
  end AndOfReals;

  model WrongArity "sin takes one argument"
    Real y;
  equation
    y = sin(time, 2); // invalid: takes 1 argument
  end WrongArity;

  model UnknownFunction "a function nobody declared"
    Real y;
  equation
    y = frobnicate(time); // invalid: frobnicate
  end UnknownFunction;

  model StringEquation "a String is not a Real"
    Real y;
  equation
    y = "one"; // invalid: type error
  end StringEquation;

  model RealCondition "the condition of an if-expression is Boolean"
    Real y;
  equation
    y = if time then 1 else 2; // invalid: needs a Boolean
  end RealCondition;

  model DerExpression "der() of expressions, by the chain rule; semiLinear"
    Real x(start = 1, fixed = true);
    Real y;
    Real z;
    Real w;
    parameter Real k = 3;
  equation
    der(x) = -x;
    y = der(x * x);
    z = der(k * sin(time) + x / (1 + time));
    w = semiLinear(time - 0.5, 2, -1) + semiLinear(-1, 1, k);
  end DerExpression;

  model DerOfDer "der() of an expression that holds der()"
    Real x(start = 1, fixed = true);
    Real y;
  equation
    der(x) = -x;
    y = der(x * der(x)); // unsupported: der() of an expression that holds der()
  end DerOfDer;

  model PreOfContinuous "pre() of a continuous-time Real"
    Real x(start = 0, fixed = true);
    Real y;
  equation
    der(x) = 1;
    y = pre(x); // invalid: continuous-time variable
  end PreOfContinuous;

  model AssertOnReal "the condition of an assert is Boolean"
    Real y = time;
  equation
    assert(y, "y is zero"); // invalid: must be Boolean
  end AssertOnReal;

  model Delay "delay() (MLS 3.7.4.1) of an expression of time, of a state (a delay differential equation) and with delayMax"
    parameter Real T = 0.2;
    Real y;
    Real x(start = 1, fixed = true);
    Real z;
  equation
    y = delay(sin(10 * time), T);
    der(x) = -delay(x, T, 0.5);
    z = delay(2 * x, 0.1);
  end Delay;

  model DelayOfInput "delay() of an input: the inputs as set at each communication point are in the history"
    input Real u(start = 2);
    Real x(start = 0, fixed = true);
    Real y;
  equation
    y = delay(u, 0.1);
    der(x) = delay(3 * u, 0.25);
  end DelayOfInput;
end Ch03;
