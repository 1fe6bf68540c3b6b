// Specification chapter 8: equations (for, if, when, initial equations, assert, reinit).
package Ch08
  model ForOne "for-equation, range from a parameter"
    parameter Integer n = 3;
    Real x[n](each start = 1, each fixed = true);
  equation
    for i in 1:n loop
      der(x[i]) = -i * x[i];
    end for;
  end ForOne;

  model ForTwo "nested for-equations and a two-iterator for"
    Real a[2, 3];
    Real b[2, 2];
  equation
    for i in 1:2 loop
      for j in 1:3 loop
        a[i, j] = i * 10 + j + time;
      end for;
    end for;
    for i in 1:2 loop
      for j in 1:2 loop
        b[i, j] = i - j;
      end for;
    end for;
  end ForTwo;

  model IfParameter "if-equation with a parameter condition"
    parameter Boolean fast = false;
    Real x(start = 1, fixed = true);
  equation
    if fast then
      der(x) = -2 * x;
    else
      der(x) = -x;
    end if;
  end IfParameter;

  model IfTime "if-equation with a time-varying condition"
    Real x(start = 0, fixed = true);
    Real y;
  equation
    if time < 0.5 then
      der(x) = 1;
      y = 1;
    elseif time < 0.8 then
      der(x) = -1;
      y = 2;
    else
      der(x) = 0;
      y = 3;
    end if;
  end IfTime;

  model InitialEquation "a steady state from an initial equation"
    Real x;
  equation
    der(x) = 1 - x + 0 * time;
  initial equation
    der(x) = 0.5;
  end InitialEquation;

  model FixedFalseParameter "a parameter with fixed=false, computed by an initial equation; one bound to it follows"
    parameter Real p(fixed = false, start = 1);
    parameter Real q = 3 * p;
    Real x(start = 2, fixed = true);
    Real y;
  initial equation
    p = 2 * x;
  equation
    der(x) = -p * x;
    y = q + x;
  end FixedFalseParameter;

  model FreeParameterStart "a fixed start value that depends on a parameter the initial equations compute"
    parameter Real p(fixed = false);
    parameter Real q = p + 1;
    Real x(start = p, fixed = true);
    Real v(start = 2 * q, fixed = true);
  initial equation
    p = 2;
  equation
    der(x) = -x;
    der(v) = 0;
  end FreeParameterStart;
  model FreeParameterLoop "a fixed=false parameter the initial equations compute from a state whose start reads it"
    parameter Real p(fixed = false, start = 1);
    Real x(start = 3 - p, fixed = true);
  initial equation
    p = x * x;
  equation
    der(x) = -p * x;
  end FreeParameterLoop;

  model AssertOk "an assert that holds"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    assert(x > 0, "x stays positive");
  end AssertOk;

  model AssertFails "an error-level assert violated at t = ln 2"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    assert(x > 0.5, "x fell below one half");
  end AssertFails;

  model AssertWarning "a warning-level assert logs and goes on"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    assert(x > 0.5, "x below one half", AssertionLevel.warning);
  end AssertWarning;

  model WhenCounter "when with pre(): count the crossings of x = 0.5"
    Real x(start = 1, fixed = true);
    discrete Integer n(start = 0, fixed = true);
  equation
    der(x) = -x;
    when x < 0.5 then
      n = pre(n) + 1;
    end when;
  end WhenCounter;

  model BouncingBall "when with reinit"
    Real h(start = 1, fixed = true);
    Real v(start = 0, fixed = true);
  equation
    der(h) = v;
    der(v) = -9.81;
    when h < 0 then
      reinit(v, -0.8 * pre(v));
    end when;
  end BouncingBall;

  model Sampled "sample(): a zero-order hold of time"
    discrete Real d(start = 0, fixed = true);
  equation
    when sample(0, 0.1) then
      d = time;
    end when;
  end Sampled;

  model IfResidual "if-equation whose branches define different variables first"
    Real a;
    Real b;
  equation
    if time < 0.5 then
      a = 1;
      b = a + time;
    else
      b = 2;
      a = b - time;
    end if;
  end IfResidual;

  model IfResidualForm "if-equation whose branches have different left-hand sides (the residual form): solved branch by branch"
    Real a;
    Real b;
  equation
    if time < 0.5 then
      a = 1;
      b = a + time;
    else
      b = 2;
      0 = a - b + time;
    end if;
  end IfResidualForm;

  model WhenElsewhen "elsewhen fires only when the earlier branch does not"
    Real x(start = 0, fixed = true);
    discrete Integer mode(start = 0, fixed = true);
  equation
    der(x) = 1;
    when x > 0.3 then
      mode = 1;
    elsewhen x > 0.6 then
      mode = 2;
    end when;
  end WhenElsewhen;

  model EdgeChangeInitial "edge(), change(), initial() and a when on a Boolean"
    Boolean late;
    discrete Integer rising(start = 0, fixed = true);
    discrete Integer changes(start = 0, fixed = true);
    discrete Real t0(start = -1, fixed = true);
    discrete Real tLate(start = -1, fixed = true);
  equation
    late = time > 0.5;
    when edge(late) then
      rising = pre(rising) + 1;
    end when;
    when change(late) then
      changes = pre(changes) + 1;
    end when;
    when initial() then
      t0 = time;
    end when;
    when late then
      tLate = time;
    end when;
  end EdgeChangeInitial;

  model WhenTerminal "terminal(): the last value of x, when the simulation ends"
    Real x(start = 1, fixed = true);
    discrete Real last(start = 0, fixed = true);
  equation
    der(x) = -x;
    when terminal() then
      last = x;
    end when;
  end WhenTerminal;

  model Terminate "terminate() in a when: the simulation ends where x reaches 0.5 (test_events)"
    Real x(start = 0, fixed = true);
  equation
    der(x) = 1;
    when x > 0.5 then
      terminate("x reached 0.5");
    end when;
  end Terminate;

  model IfBranchCount "if-equation with a time-varying condition and unequal branches"
    Real x;
    Real y;
  equation
    x = time;
    if time < 0.5 then // invalid: same number of plain equations
      y = 1;
      x = 2;
    else
      y = 2;
    end if;
  end IfBranchCount;

  model ForUnknownRange "a for range that is not known when flattened"
    Real x[3];
  equation
    for i in 1:integer(time) loop // invalid: must be known
      x[i] = i;
    end for;
  end ForUnknownRange;
  model IfThreeUnknowns "branches with different left-hand sides for three unknowns, a simultaneous pair in one"
    Real a;
    Real b;
    Real c;
  equation
    if time < 0.5 then
      a = 1;
      b = a + time;
      c = a + b;
    else
      0 = c - 2;
      0 = a + b - c;
      0 = a - b - time;
    end if;
  end IfThreeUnknowns;

  model IfNewtonBranch "one branch nonlinear: solved by Newton there, explicitly in the other"
    Real a(start = 1);
    Real b;
  equation
    if time < 0.5 then
      a = 1;
      b = a + time;
    else
      b = 2;
      0 = a ^ 3 + a - b - time;
    end if;
  end IfNewtonBranch;

  model IfParameterResidual "parameter conditions, different left-hand sides, beside a time-varying if-equation"
    parameter Boolean swap = true;
    parameter Real k = 3;
    Real a;
    Real b;
    Real y;
  equation
    if swap then
      0 = a - k * time;
      b = a + 1;
    else
      a = 1;
      0 = b - a;
    end if;
    if time < 0.5 then
      y = a;
    else
      y = b;
    end if;
  end IfParameterResidual;

  model IfElseifResidual "elseif: three branches determining different variables first"
    Real a;
    Real b;
  equation
    if time < 0.3 then
      a = 1;
      b = a + time;
    elseif time < 0.6 then
      b = 2;
      0 = a + b - time;
    else
      0 = a - 3;
      0 = b - a * time;
    end if;
  end IfElseifResidual;

  model IfStateDerivative "der(x) given by a different equation in each branch"
    Real x(start = 1, fixed = true);
    Real y;
  equation
    if time < 0.5 then
      der(x) = -x;
      y = der(x);
    else
      0 = y - 1;
      0 = der(x) + x - y;
    end if;
  end IfStateDerivative;

  model IfBooleanCondition "a Boolean variable switches branches with different left-hand sides"
    Boolean late;
    Real a;
    Real b;
  equation
    late = time > 0.5;
    if not late then
      a = 1;
      b = a + time;
    else
      b = 2;
      0 = a - b + time;
    end if;
  end IfBooleanCondition;

  model IfSingularBranch "a branch whose equations do not determine the unknowns"
    Real a;
    Real b;
  equation
    if time < 0.5 then // unsupported: singular
      a = 1;
      b = 2;
    else
      0 = a + b - 1;
      0 = 2 * a + 2 * b - time;
    end if;
  end IfSingularBranch;

  model IfConditionOnUnknown "the condition reads a variable its branches determine: a mixed system the event iteration settles (at t = 0 the else-branch gives a = 2 > 0.5, the then-branch a = 1 holds)"
    Real a;
    Real b;
  equation
    if a > 0.5 then
      a = 1;
      b = a + time;
    else
      b = 2;
      0 = a - b + time;
    end if;
  end IfConditionOnUnknown;

  model IfElseifCount "elseif branches with different left-hand sides and unequal equation counts"
    Real a;
    Real b;
  equation
    b = time;
    if time < 0.3 then // invalid: same number of plain equations
      a = 1;
    elseif time < 0.6 then
      0 = a - b;
      0 = b - time;
    else
      0 = a + b;
    end if;
  end IfElseifCount;

  model DerThroughInput "der() of a variable defined from an input: the input's rate enters through the chain"
    input Real u(start = 0.5);
    Real theta(start = 0, fixed = true);
    Real phi "theta relative to u";
    output Real w;
  equation
    phi = theta - u;
    w = der(phi);
    der(theta) = -2 * w - theta;
  end DerThroughInput;

  model DerThroughLinear "der() of a variable an equation determines linearly from an input, not written alone"
    input Real u(start = 0.5);
    Real theta(start = 0, fixed = true);
    Real phi;
    output Real w;
  equation
    theta = 2 * phi + u;
    w = der(phi);
    der(theta) = -2 * w - theta;
  end DerThroughLinear;

  connector Flange "angle and cut torque"
    Real phi;
    flow Real tau;
  end Flange;

  model Damper "viscous damper between two flanges, on their relative angle"
    parameter Real d = 1;
    Flange a;
    Flange b;
    Real phi_rel;
    Real w_rel;
  equation
    phi_rel = b.phi - a.phi;
    w_rel = der(phi_rel);
    b.tau = d * w_rel;
    a.tau = -b.tau;
  end Damper;

  model Support "a flange at the angle phi"
    Flange a;
    Real phi;
  equation
    a.phi = phi;
  end Support;

  model Body "a unit inertia on a flange"
    Flange a;
    Real theta(start = 0, fixed = true);
    Real w(start = 0, fixed = true);
  equation
    a.phi = theta;
    w = der(theta);
    der(w) = a.tau;
  end Body;

  model DerThroughSharedSupport "der() through a connection set at an input angle shared by three dampers: each
    damper's a.phi is also solvable from its own phi_rel, a dead end the chain must leave for the set's alias"
    input Real u(start = 0.5);
    output Real w;
    output Real theta;
    Support base;
    Body body;
    Damper d1;
    Damper d2;
    Damper d3;
  equation
    base.phi = u;
    connect(d1.a, base.a);
    connect(d2.a, base.a);
    connect(d3.a, base.a);
    connect(d1.b, body.a);
    connect(d2.b, body.a);
    connect(d3.b, body.a);
    w = body.w;
    theta = body.theta;
  end DerThroughSharedSupport;

  model DerThroughSine "der() of sin(input): the chain rule, cos(u) der(u)"
    input Real u(start = 0.5);
    Real s;
    Real x(start = 0, fixed = true);
  equation
    s = sin(u);
    der(x) = der(s);
  end DerThroughSine;

  function ceiling "a runtime loop: compiled to C, no symbolic derivative"
    input Real u;
    output Real y;
  algorithm
    y := 0;
    while y < u loop
      y := y + 0.25 * u;
    end while;
  end ceiling;

  model DerThroughCFunction "der() of a C function of an input"
    input Real u(start = 0.5);
    Real s;
    Real x(start = 0, fixed = true);
  equation
    s = ceiling(u); // unsupported: derivative of input 'u' needed through an expression without a derivative
    der(x) = der(s);
  end DerThroughCFunction;
  model InitialPre "pre() of a when-assigned Integer set by an initial equation; der(x) = k with k from the when"
    discrete Integer k;
    Real x(start = 0, fixed = true);
  initial equation
    pre(k) = 3;
  equation
    der(x) = k;
    when sample(0.5, 1) then
      k = pre(k) + 1;
    end when;
  end InitialPre;
  model ReinitOutsideWhen "reinit() belongs in a when"
    Real x(start = 1, fixed = true);
  equation
    der(x) = -x;
    reinit(x, 2); // invalid: allowed only in the body of a 'when'
  end ReinitOutsideWhen;
end Ch08;
