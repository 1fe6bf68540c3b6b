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

  function sort "insertion sort: a while loop whose trip count depends on the values"
    input Real v[4];
    output Real w[4];
  protected
    Integer j;
    Real x;
  algorithm
    w := v;
    for i in 2:size(v, 1) loop
      x := w[i];
      j := i - 1;
      while j >= 1 and w[j] > x loop
        w[j + 1] := w[j];
        j := j - 1;
      end while;
      w[j + 1] := x;
    end for;
  end sort;

  model SortArray "an array in and out of a function translated to C, indexed at run time"
    Real x[4] = {sin(5 * time), time, 1 - time, 0.5 * cos(3 * time)};
    Real w[4];
  equation
    w = sort(x);
  end SortArray;

  function dominant "dominant eigenvalue of a symmetric matrix, by power iteration until it settles"
    input Real A[2, 2];
    output Real lambda;
  protected
    Real x[2] = {1, 1};
    Real y[2];
    Real previous;
  algorithm
    lambda := 0;
    previous := 1;
    while abs(lambda - previous) > 1e-13 loop
      previous := lambda;
      for i in 1:2 loop
        y[i] := A[i, 1] * x[1] + A[i, 2] * x[2];
      end for;
      lambda := (x[1] * y[1] + x[2] * y[2]) / (x[1] ^ 2 + x[2] ^ 2);
      x := y / sqrt(y[1] ^ 2 + y[2] ^ 2);
    end while;
  end dominant;

  model PowerIteration "a matrix input, local arrays with a binding, whole-array arithmetic"
    Real y;
  equation
    y = dominant({{2, time}, {time, 1}});
  end PowerIteration;

  function partialSums "w[k] = v[1] + ... + v[k] up to k = n (beyond, w[k] = v[k]), by recursion"
    input Real v[3];
    input Integer n;
    output Real w[3];
  algorithm
    if n <= 1 then
      w := v;
    else
      w := partialSums(v, n - 1);
      w[n] := w[n - 1] + v[n];
    end if;
  end partialSums;

  model ArrayRecursion "a recursive function whose array output its C body assigns from its own call"
    Real w[3];
  equation
    w = partialSums({time, 2 * time, 1}, 3);
  end ArrayRecursion;

  function firstAbove "position of the first element of v above x (past the end, v[k] fails the call)"
    input Real v[5];
    input Real x;
    output Integer k;
    output Real s "sum of the elements before it";
  algorithm
    k := 1;
    s := 0;
    while v[k] <= x loop
      s := s + v[k];
      k := k + 1;
    end while;
  end firstAbove;

  model IndexAtRunTime "a subscript known only at run time: past the end from t = 1.1 on (test_cfunctions.py)"
    Real k;
    Real s;
  equation
    (k, s) = firstAbove({0.2, 0.4, 0.6, 0.8, 1.1}, time);
  end IndexAtRunTime;

  model ArgumentTooLarge "an array variable larger than the function's input"
    Real x[6] = {0.2, 0.4, 0.6, 0.8, 1.1, time};
    Real k;
    Real s;
  equation
    (k, s) = firstAbove(x, time); // invalid: is larger than input 'v'
  end ArgumentTooLarge;

  function root "Newton's square root, for x >= 0 only"
    input Real x;
    output Real r;
  algorithm
    assert(x >= 0, "root needs x >= 0");
    r := max(x, 1);
    while abs(r * r - x) > 1e-12 * max(x, 1) loop
      r := (r + x / r) / 2;
    end while;
  end root;

  model AssertInFunction "an assert in a function translated to C: violated from t = 1.2 on (test_cfunctions.py)"
    Real y;
  equation
    y = root(1.2 - time);
  end AssertInFunction;

  function total "v[k] + ... + v[end], by recursion"
    input Real v[:];
    input Integer k = 1;
    output Real s;
  algorithm
    s := if k > size(v, 1) then 0 else v[k] + total(v, k + 1);
  end total;

  model OpenSize "an array input of a size known only from the call: its C translation takes the call's size"
    Real y;
  equation
    y = total({time, 1});
  end OpenSize;

  function cumulative "w[k] = v[1] + ... + v[k]: an output sized by the input"
    input Real v[:];
    output Real w[size(v, 1)];
  protected
    Integer k;
  algorithm
    w[1] := v[1];
    k := 2;
    while k <= size(v, 1) loop
      w[k] := w[k - 1] + v[k];
      k := k + 1;
    end while;
  end cumulative;

  function mean "a local sized from the input, passed on to another function translated to C"
    input Real v[:];
    output Real m;
  protected
    Real padded[size(v, 1) + 1];
    Integer k;
  algorithm
    padded[size(v, 1) + 1] := 0;
    k := 1;
    while k <= size(v, 1) loop
      padded[k] := v[k];
      k := k + 1;
    end while;
    m := total(padded) / size(v, 1);
  end mean;

  model OpenSizes "one function of an open size called with two sizes, sizes passed on between C functions"
    Real x[3] = {time, 2, 3 * time};
    Real w[3];
    Real u[2];
    Real m;
  equation
    w = cumulative(x);
    u = cumulative({1, time});
    m = mean(x);
  end OpenSizes;

  model Slice "slices in functions translated to C: read, assigned, passed on (recursion on ever shorter slices)"
    function total "v[1] + ... + v[end], by recursion on v[2:size(v, 1)] (one C function per size, down to 1)"
      input Real v[:];
      output Real s;
    algorithm
      s := if size(v, 1) == 1 then v[1] else v[1] + total(v[2:size(v, 1)]);
    end total;
    function columnTotals "w[j] = A[1, j] + ... + A[end, j], by recursion on the rows below the first"
      input Real A[:, 3];
      output Real w[3];
    algorithm
      if size(A, 1) == 1 then
        w := A[1];
      else
        w := columnTotals(A[2:size(A, 1), :]);
        w[1:2:3] := w[1:2:3] + A[1, 1:2:3];
        w[2] := w[2] + total(A[:, 2]) - total(A[2:size(A, 1), 2]);
      end if;
    end columnTotals;
    Real y;
    Real w[3];
  equation
    y = total({time, 2, 3 * time, 4});
    w = columnTotals({{1, 2, time}, {4, 5 * time, 6}, {7, 8, 9}});
  end Slice;

  model SliceAtRunTime "a slice whose bounds are known only at run time"
    function head
      input Real v[4];
      input Integer n;
      output Real s;
    protected
      Real w[2];
    algorithm
      w := v[1:n];
      s := 0;
      while s < w[1] loop
        s := s + 1;
      end while;
    end head;
    Real y;
  equation
    y = head({1, 2 * time, 3, 4}, 2);
  end SliceAtRunTime;

  model EndlessSizes "a recursion whose argument sizes grow: refused at translation time"
    function grow
      input Real v[:];
      output Real s;
    protected
      Real w[size(v, 1) + 1];
    algorithm
      w[1] := 0;
      w[2:size(v, 1) + 1] := v;
      s := if v[1] > 10 then v[1] else grow(w); // unsupported: for more than 100 sets of argument sizes
    end grow;
    Real y;
  equation
    y = grow({time});
  end EndlessSizes;

  model ArrayExpressions "sum, product, min, max, a reduction, array +- scalar, matrix and vector products in C"
    function stats
      input Real A[2, 2];
      input Real x[2];
      output Real s[6];
    protected
      Real y[2];
      Real B[2, 2];
      Real r;
    algorithm
      y := 1 + A * x;
      B := A * A - 1;
      s[1] := sum(y);
      s[2] := product(B);
      s[3] := min(y) + max(B[1]) + B[2, 2:-1:1] * {1, 10};
      s[4] := x * y + x * A * x;
      s[5] := sum(A[i, i] * x[i] for i in 1:size(x, 1));
      r := max(x * x, 1);
      while abs(r * r - x * x) > 1e-12 * max(x * x, 1) loop
        r := (r + x * x / r) / 2;
      end while;
      s[6] := r;
    end stats;
    Real s[6];
  equation
    s = stats({{1, time}, {2, 3}}, {1 + time, 2});
  end ArrayExpressions;

  model ConstantIndexOutOfRange "a constant subscript beyond the array's size"
    function count
      input Real v[3];
      output Real n;
    algorithm
      n := 0;
      while n < v[4] loop // invalid: out of range
        n := n + 1;
      end while;
    end count;
    Real y;
  equation
    y = count({1, 2, 10 * time});
  end ConstantIndexOutOfRange;

  model WarningAssert "an assert of level warning in a function translated to C"
    function count
      input Real u;
      output Real n;
    algorithm
      assert(u < 5, "large u", AssertionLevel.warning);
      n := 0;
      while n < u loop
        n := n + 1;
      end while;
    end count;
    Real y;
  equation
    y = count(10 * time);
  end WarningAssert;

  model GenerateEventsInC "a function that asks for events (MLS 12.7.1) but must be translated to C"
    function halve
      input Real u;
      output Real y;
    algorithm
      y := u;
      while y > 1 loop
        y := y / 2;
      end while;
      annotation(GenerateEvents = true); // unsupported: cannot generate events from a function translated to C
    end halve;
    Real y;
  equation
    y = halve(1 + 10 * time);
  end GenerateEventsInC;

  record Pair "a complex number a + i b"
    Real a;
    Real b;
  end Pair;

  record Bounds "defaults, which constructor calls may leave out (in a model they would be bindings)"
    Real high = 1;
    Integer most = 1000 "halvings at most";
  end Bounds;

  function pairPower "p^n by recursion: a record input, output, constructor calls and whole-record assignment"
    input Pair p;
    input Integer n;
    output Pair q;
  algorithm
    if n == 0 then
      q := Pair(1, 0);
    else
      q := pairPower(p, n - 1);
      q := Pair(b = q.a * p.b + q.b * p.a, a = q.a * p.a - q.b * p.b);
    end if;
  end pairPower;

  model RecordRecursion "(time + i)^3 and (1 + i time)^2 from a recursive function taking and returning a record"
    Pair z;
    Pair s;
  equation
    z = pairPower(Pair(time, 1), 3);
    s = pairPower(Pair(b = time, a = 1), 2);
  end RecordRecursion;

  record Halving "a record with an array field and a nested record"
    Real n "Real: an Integer in a model changes only at events";
    Real total;
    Real last[2];
    Pair w;
  end Halving;

  function halvings "halves x until it is at most bounds.high: record locals, field assignment, a nested record"
    input Real x;
    input Bounds bounds;
    output Halving h;
  protected
    Pair w = Pair(x, 0);
    Pair swap;
  algorithm
    h := Halving(0, 0, {0, 0}, w);
    while w.a > bounds.high and h.n < bounds.most loop
      w := Pair(w.a / 2, w.b + 1);
      h.n := h.n + 1;
      h.total := h.total + w.a;
    end while;
    swap := w;
    swap := Pair(swap.b, swap.a);
    h.last := {swap.a, swap.b};
    h.w := w;
  end halvings;

  model RecordWhile "a while loop over record fields, its record result taken field by field"
    Halving h;
  equation
    h = halvings(1 + 10 * time, Bounds(most = 50));
  end RecordWhile;

  model RecordInlined "functions the front end inlines, with record inputs, outputs and locals"
    record State
      Real p;
      Real v;
    end State;
    function step "a constructor returned"
      input State s;
      input Real dt;
      output State r;
    algorithm
      r := State(p = s.p + dt * s.v, v = s.v);
    end step;
    function swap "field assignments, a local record bound to the input, a whole assignment reading itself"
      input State s;
      output State r;
    protected
      State w = s;
    algorithm
      w := State(w.v, w.p);
      r.p := w.p;
      r.v := 2 * w.v;
    end swap;
    function energy "a record input read field by field"
      input State s;
      output Real e;
    algorithm
      e := s.p * s.v;
    end energy;
    function twice "a record a function returns, assigned whole"
      input State s;
      input Real dt;
      output State r;
    algorithm
      r := step(s, dt);
      r := step(r, dt);
    end twice;
    State s;
    State b = step(State(p = 1, v = 2), time);
    State w = swap(b);
    Real e = energy(b);
    Real f = energy(twice(b, time)) "a record result as an argument";
  equation
    s = step(State(p = 1, v = 2), time);
  end RecordInlined;

  model NestedRecordOutput "a nested record returned by an inlined function; an array element assigned in a body"
    record Outer
      RecordInlined.State i;
      Real w[2];
    end Outer;
    function nest
      input Outer o;
      output Outer r;
    algorithm
      r := o;
      r.i.p := o.i.v;
    end nest;
    function twice "the element assignment, which the front end's inlining drops, makes it C"
      input Real x;
      output Real w[2];
    algorithm
      w := {x, 3};
      w[2] := 2 * x;
    end twice;
    Outer q;
    Real w[2];
  equation
    q = nest(Outer(RecordInlined.State(1, time), {time, 3}));
    w = twice(time);
  end NestedRecordOutput;

  model RecordChosenInlined "a record argument of an inlined function chosen by an if-expression"
    function energy
      input RecordInlined.State s;
      output Real e;
    algorithm
      e := s.p * s.v;
    end energy;
    Real y;
  equation
    y = energy(if time > 0.5 then RecordInlined.State(1, 2) else RecordInlined.State(2, 3));
  end RecordChosenInlined;

  model RecordArrayInC "arrays of records in a function translated to C (an input, a local), field by field"
    function norms
      input Pair p[2];
      output Real y;
    protected
      Integer k = 0;
      Pair w[2] "the squares";
    algorithm
      while k < 2 loop
        k := k + 1;
        w[k].a := p[k].a ^ 2;
        w[k].b := p[k].b ^ 2;
      end while;
      y := w[1].a + w[2].a + w[1].b + w[2].b;
    end norms;
    Real y;
  equation
    y = norms({Pair(time, 1), Pair(1, time)});
  end RecordArrayInC;

  model RecordArrayElementInC "a whole element of an array of records in a function translated to C"
    function first
      input Pair p[2];
      output Real y;
    protected
      Pair w[2];
      Integer k = 0;
    algorithm
      while k < 2 loop
        k := k + 1;
        w[k] := p[k]; // unsupported: an element of an array of records is read and assigned field by field
      end while;
      y := w[1].a;
    end first;
    Real y;
  equation
    y = first({Pair(time, 1), Pair(1, time)});
  end RecordArrayElementInC;

  model RecordExtendsInC "a record extending another, in a function translated to C"
    record Scaled "a Pair and a scale"
      extends Pair;
      Real k;
    end Scaled;
    function grow "k (a, b), halved while a > 1"
      input Scaled s;
      output Scaled r;
    algorithm
      r := Scaled(s.a * s.k, s.b * s.k, 1);
      while r.a > 1 loop
        r.a := r.a / 2;
        r.b := r.b / 2;
      end while;
    end grow;
    Scaled z;
  equation
    z = grow(Scaled(a = 1.2 + 0.5 * time, b = time, k = 2));
  end RecordExtendsInC;

  model ArrayOutputInExpression "the array output of a function translated to C inside expressions"
    function halves "x halved until at most 1, the number of halvings, x"
      input Real x;
      output Real w[3];
    protected
      Real v = x;
      Integer k = 0;
    algorithm
      while v > 1 loop
        v := v / 2;
        k := k + 1;
      end while;
      w := {v, k, x};
    end halves;
    function grid "a matrix, through a while loop"
      input Real x;
      output Real m[2, 2];
    protected
      Integer k = 0;
    algorithm
      while k < 1 loop
        k := k + 1;
      end while;
      m := [x, 1; 2, 3 * x];
    end grid;
    Real y, z;
    Real q[2];
  equation
    y = sum(halves(1.2 + time)) + 2 * max(halves(3 + time));
    z = sum(grid(time) * {1, 1});
    q = grid(time) * {1, 2};
  end ArrayOutputInExpression;

  model RecordStringFieldInC "a record with a String field in a function translated to C"
    record Named
      Real x;
      String label; // unsupported: field 'label' of record
    end Named;
    function halve
      input Named n;
      output Real y;
    algorithm
      y := n.x;
      while y > 1 loop
        y := y / 2;
      end while;
    end halve;
    Real y;
  equation
    y = halve(Named(1 + 10 * time, "x"));
  end RecordStringFieldInC;

  function squareSmooth "an annotation before the algorithm"
    input Real x;
    output Real y;
    annotation(smoothOrder = 2);
  algorithm
    y := x * x;
  end squareSmooth;

  function cubeInline "annotations after the algorithm"
    input Real x;
    output Real y;
  algorithm
    y := x ^ 3;
    annotation(Inline = true, LateInline = true);
  end cubeInline;

  model AnnotatedFunctions "annotated functions in declaration equations, a binding, a start value, der(), a when"
    parameter Real p = squareSmooth(3);
    discrete Real d(start = 0, fixed = true);
    Real y = squareSmooth(time);
    Real z = cubeInline(time) + squareSmooth(2);
    Real v = p * time;
    Real x(start = 0, fixed = true);
    Real w(start = cubeInline(2), fixed = true);
  equation
    der(x) = squareSmooth(time);
    der(w) = -w;
    when time > 0.5 then
      d = cubeInline(p) - squareSmooth(p);
    end when;
  end AnnotatedFunctions;

  function externalSin "the C math library's sin"
    input Real x;
    output Real y;
  external "C" y = sin(x) annotation(Library = "m");
  end externalSin;

  function scaledSum "C code of the model's own, in Include"
    input Real x;
    input Integer n;
    output Real y;
  external "C" annotation(Include = "double scaledSum(double x, int n) { return n * x + 1; }");
  end scaledSum;

  function cubicHeader "a header of the package's Resources/Include"
    input Real x;
    output Real y;
  external "C" y = ch12_cube(x) annotation(Include = "#include \"ch12_external.h\"",
                                           IncludeDirectory = "modelica://Ch12/Resources/Include");
  end cubicHeader;

  model ExternalC "external C functions: the math library, Include code, a header; in der() and its Jacobian"
    Real y = externalSin(time);
    Real z = scaledSum(time, 3);
    Real x(start = 1, fixed = true);
  equation
    der(x) = -cubicHeader(x);
  end ExternalC;

  model ExternalBuiltin "external \"builtin\" functions (the MSL's way to name a built-in), called qualified and through an import"
    package Fns
      function sine
        input Real u;
        output Real y;
      external "builtin" y = sin(u);
      end sine;
      function angle
        input Real u1;
        input Real u2;
        output Real y;
      external "builtin" y = atan2(u1, u2);
      end angle;
      function tanh
        input Real u;
        output Real y;
      external "builtin";
      end tanh;
    end Fns;
    import Ch12.ExternalBuiltin.Fns.*;
    Real y = Fns.sine(time) + angle(u2 = 1 + time, u1 = 1) + tanh(2 * time);
  end ExternalBuiltin;
  model ExternalBuiltinUnknown "an external \"builtin\" function naming no built-in"
    function f
      input Real u;
      output Real y;
    external "builtin" y = frobnicate(u); // unsupported: which is no built-in function
    end f;
    Real y = f(time);
  end ExternalBuiltinUnknown;
  model ExternalFortran "an external FORTRAN 77 function"
    function f
      input Real x;
      output Real y;
    external "FORTRAN 77" y = f(x); // unsupported: only external "C" and "builtin" are supported
    end f;
    Real y = f(time);
  end ExternalFortran;

  model ExternalArray "an array input of an external C function"
    function total
      input Real v[2]; // unsupported: input Real[] 'v' is not supported
      output Real y;
    external "C";
    end total;
    Real y = total({time, 1});
  end ExternalArray;

  model ExternalUndefined "an external C function that no Include defines"
    function g
      input Real x;
      output Real y;
    external "C" y = ch12_nowhere(x); // invalid: is defined nowhere
    end g;
    Real y = g(time);
  end ExternalUndefined;

  model InputGivenTwice "an input given by position and by name"
    Real y;
  equation
    y = triple(time, a = 1); // invalid: input 'a' is given twice
  end InputGivenTwice;

  model MissingInput "an input without a default left out"
    Real y;
  equation
    y = triple(b = 1); // invalid: input 'a' is not given
  end MissingInput;

  model AssignedInput "a function assigning its input"
    function clamp
      input Real u;
      output Real y;
    algorithm
      u := min(u, 1); // invalid: assigns its input 'u'
      y := u;
    end clamp;
    Real y = clamp(time);
  end AssignedInput;
  model ArrayOutputInBinding "a declaration equation taking a function's array output"
    function twice
      input Real u[3];
      output Real y[3];
    algorithm
      y := 2 * u;
    end twice;
    Real y[3] = twice({1, 2, time});
  end ArrayOutputInBinding;
end Ch12;
