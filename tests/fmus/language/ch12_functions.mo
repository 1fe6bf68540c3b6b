// Specification chapter 12: functions.
package Ch12
  function triple "for loop, default argument"
    input Real a;
    input Real b = 2;
    output Real c;
  algorithm
    c := 0;
    for i in 1:3 loop
      c := c + a;
    end for;
    c := c * b;
  end triple;

  function polar "two outputs"
    input Real x;
    input Real y;
    output Real r;
    output Real phi;
  algorithm
    r := sqrt(x ^ 2 + y ^ 2);
    phi := atan2(y, x);
  end polar;

  function clip "if statement"
    input Real u;
    input Real limit = 1;
    output Real y;
  algorithm
    if u > limit then
      y := limit;
    elseif u < -limit then
      y := -limit;
    else
      y := u;
    end if;
  end clip;

  function nested "a function calling a function"
    input Real u;
    output Real y;
  algorithm
    y := clip(2 * u, limit = 0.5) + triple(u);
  end nested;

  function countUp "while loop"
    input Real u;
    output Real y;
  protected
    Real k;
  algorithm
    y := 0;
    k := 0;
    while k < 3 loop
      k := k + 1;
      y := y + k * u;
    end while;
  end countUp;

  function firstSquares "break inside a while loop: u times the number of squares up to 10"
    input Real u;
    output Real y;
  protected
    Integer k;
  algorithm
    k := 0;
    y := 0;
    while true loop
      k := k + 1;
      if k * k > 10 then
        break;
      end if;
      y := y + u;
    end while;
  end firstSquares;

  function early "return inside an if"
    input Real u;
    output Real y;
  algorithm
    y := u;
    if u > 0 then
      return;
    end if;
    y := -u;
  end early;

  record Point
    Real x;
    Real y;
    Real w;
  end Point;

  record Segment
    Point a;
    Point b;
  end Segment;

  function scaled "a function returning a record, assigned field by field"
    input Real u;
    output Point p;
  algorithm
    p.x := u;
    p.y := 2 * p.x;
    p.w := p.x + p.y;
  end scaled;

  model RecordConstructor "record constructors (positional, named, defaults) and record equations"
    Point p;
    Point q;
    Segment s;
  equation
    p = Point(time, w = 3, y = 2);
    q = p;
    s.a = Point(y = -time, x = 1, w = 1);
    s.b = s.a;
  end RecordConstructor;

  model RecordFunction "r = f(x) with f returning a record"
    Point p;
  equation
    p = scaled(1 + time);
  end RecordFunction;

  model RecordUnknownField "a record constructor with a field the record does not have"
    Point p;
  equation
    p = Point(x = time, z = 1, y = 2); // invalid: has no field named 'z'
  end RecordUnknownField;

  model RecordTooManyArguments "four arguments for three fields"
    Point p;
  equation
    p = Point(1, 2, 3, time); // invalid: takes 3 argument(s), not 4
  end RecordTooManyArguments;

  model RecordMissingField "a field without a value or a default"
    Point p;
  equation
    p = Point(w = time); // invalid: gives no value to field 'x'
  end RecordMissingField;

  model Defaults "default and named arguments, a for loop in a function"
    Real y1;
    Real y2;
    Real y3;
  equation
    y1 = triple(time);
    y2 = triple(b = 3, a = time);
    y3 = triple(time, 1);
  end Defaults;

  model TwoOutputs "(r, phi) = polar(x, y)"
    Real r;
    Real phi;
  equation
    (r, phi) = polar(1 + time, 1);
  end TwoOutputs;

  model Branching "a function with if/elseif and a call to another function"
    Real y;
    Real z;
  equation
    y = clip(4 * time - 2);
    z = nested(time);
  end Branching;

  model WhileLoop "a function with a while loop"
    Real y;
  equation
    y = countUp(time);
  end WhileLoop;

  model WhileBreak "a function with break inside a while loop"
    Real y;
  equation
    y = firstSquares(time);
  end WhileBreak;

  model EarlyReturn "return inside a function"
    Real y;
  equation
    y = early(time - 0.5);
  end EarlyReturn;

  model TooManyArguments "three arguments for two inputs"
    Real y;
  equation
    y = polar(1, 2, 3); // invalid: polar
  end TooManyArguments;

  model UnknownNamedArgument "a named argument the function does not have"
    Real y;
  equation
    y = triple(a = 1, c = 2); // invalid: no input named 'c'
  end UnknownNamedArgument;

  function noOutput
    input Real u;
  algorithm
  end noOutput;

  model UseNoOutput "calling a function that declares no output"
    Real y;
  equation
    y = noOutput(time); // invalid: declares no output
  end UseNoOutput;

  function recurse
    input Real u;
    output Real y;
  algorithm
    y := if u > 1 then recurse(u - 1) else u;
  end recurse;

  model Recursion "a recursive function"
    Real y;
  equation
    y = recurse(time + 3);
  end Recursion;

  function fib "Fibonacci numbers, by recursion on an Integer"
    input Integer n;
    output Integer f;
  algorithm
    if n < 2 then
      f := n;
    else
      f := fib(n - 1) + fib(n - 2);
    end if;
  end fib;

  model Fibonacci "a recursive function of an Integer argument"
    Real y;
  equation
    y = fib(integer(10 * time));
  end Fibonacci;

  function sumProd "sum and product of n, n - 1, ... down to the last term >= 1, by recursion"
    input Real n;
    output Real s;
    output Real p;
  algorithm
    if n < 1 then
      s := 0;
      p := 1;
    else
      (s, p) := sumProd(n - 1);
      s := s + n;
      p := p * n;
    end if;
  end sumProd;

  model RecursionTwoOutputs "a recursive function with two outputs"
    Real s;
    Real p;
  equation
    (s, p) = sumProd(3 + 2 * time);
  end RecursionTwoOutputs;

  function heron "square root by Heron's iteration, until it is exact"
    input Real x;
    output Real r;
  protected
    Real g;
  algorithm
    g := max(x, 1);
    while abs(g * g - x) > 1e-12 * x loop
      g := (g + x / g) / 2;
    end while;
    r := g;
  end heron;

  model LoopInDerivative "a function with a runtime loop in der(): the integrator calls it every stage"
    Real x(start = 4, fixed = true);
  equation
    der(x) = -heron(x);
  end LoopInDerivative;

  function countTo "counts one by one up to u"
    input Real u;
    output Real n;
  algorithm
    n := 0;
    while n < u loop
      n := n + 1;
    end while;
  end countTo;

  model CountToCap "a loop that reaches the iteration cap at t = 1 (beyond it: test_cfunctions.py)"
    Real y;
  equation
    y = countTo(2e6 * (time - 0.5));
  end CountToCap;
end Ch12;
