// Specification chapter 11: statements and algorithm sections.
package Ch11
  model Straight "assignments in order, a variable reassigned"
    Real x(start = 1, fixed = true);
    Real y;
  algorithm
    y := 2 * x;
    y := y + 1;
  equation
    der(x) = -x;
  end Straight;

  model IfStatement "if/elseif/else statement with a time-varying condition"
    Real y;
  algorithm
    if time < 0.3 then
      y := 1;
    elseif time < 0.6 then
      y := 2;
    else
      y := 3;
    end if;
  end IfStatement;

  model ForStatement "a for loop in an algorithm section of a model"
    Real y;
  algorithm
    y := 0;
    for i in 1:4 loop
      y := y + i * time;
    end for;
  end ForStatement;

  model WhileStatement "a while loop in an algorithm section"
    Real y;
    Real t;
  algorithm
    t := 1;
    y := 0;
    while t < 4 loop
      y := y + t * time;
      t := t + 1;
    end while;
  end WhileStatement;

  model BreakInWhile "break leaves a while loop"
    Real y;
    Real k;
  algorithm
    k := 0;
    y := 0;
    while true loop
      k := k + 1;
      if k * k > 10 then
        break;
      end if;
      y := y + time;
    end while;
  end BreakInWhile;

  model WhileOnVariable "a while loop whose trip count is known only during the simulation"
    Real y;
  algorithm
    y := 0;
    while y < 10 * time loop
      y := y + 1;
    end while;
  end WhileOnVariable;

  model BreakOnVariable "break leaves a while loop when a condition known only during the simulation holds"
    Real y;
    Real n;
  algorithm
    n := 0;
    y := 1;
    while true loop
      y := 2 * y;
      n := n + 1;
      if y > 1 + 100 * time then
        break;
      end if;
    end while;
  end BreakOnVariable;

  model NestedLoops "a for loop with a range known only during the simulation, inside a while loop"
    Real s;
    Real i;
  algorithm
    s := 0;
    i := 0;
    while i < 5 * time loop
      i := i + 1;
      for j in 1:i loop
        s := s + j;
      end for;
    end while;
  end NestedLoops;

  model WhenStatement "when statements next to assignments: sample(), a vector condition, elsewhen, an if and terminate() in the body"
    Real x(start = 0, fixed = true);
    Real v;
    Integer n(start = 0, fixed = true);
    Real y(start = 0, fixed = true);
    Integer mode(start = 0, fixed = true);
    Integer before(start = 0, fixed = true);
    Integer m(start = 0, fixed = true);
    Real z;
  equation
    der(x) = 1;
  algorithm
    v := 2 * x;
    when sample(0, 0.25) then
      n := pre(n) + 1;
      y := time;
      if n > 4 then
        terminate("five samples");
      end if;
    end when;
    when {v > 0.6, v > 1.2} then
      mode := mode + 1;
      if mode > 1 then
        before := mode;
        mode := 10 * mode;
      end if;
    end when;
    when v > 0.4 then
      m := 1;
    elsewhen v > 1.0 then
      m := 2;
    end when;
    z := n + v;
  end WhenStatement;

  model WhenReadsLater "a when statement reads a variable the section assigns after it"
    Real v;
    Integer n(start = 0, fixed = true);
  algorithm
    when v > 0.5 then // unsupported: which the section assigns after it
      n := pre(n) + 1;
    end when;
    v := time;
  end WhenReadsLater;

  model EndlessWhile "a while loop that never ends"
    Real y;
    Real k;
  algorithm
    k := 0;
    while k >= 0 loop // invalid: does not end
      k := k + 1;
    end while;
    y := k * time;
  end EndlessWhile;

  model ReadBeforeAssignInLoop "a section with a runtime loop reads what it defines before defining it"
    Real y;
  algorithm
    while y < time loop // invalid: reads 'y' before assigning it
      y := y + 1;
    end while;
  end ReadBeforeAssignInLoop;

  model ParameterAssigned "a parameter cannot be assigned"
    parameter Real k = 1; // invalid: a parameter cannot be given an equation
    Real y;
  algorithm
    k := 2;
    y := k * time;
  end ParameterAssigned;

  model ReadBeforeAssign "a section reads what it defines before defining it" // invalid: reads 'y' before assigning it
    Real y;
  algorithm
    y := y + 1;
  end ReadBeforeAssign;
  model BreakInFor "break leaves the innermost for loop, skipping the rest of its body"
    Real y;
    Real n;
  algorithm
    y := 0;
    n := 0;
    for i in 1:5 loop
      for j in 1:5 loop
        if j > i then
          break;
        end if;
        y := y + time;
      end for;
      if i >= 3 then
        break;
      end if;
      n := n + 1;
    end for;
  end BreakInFor;
  model ForParameterRange "a for loop over 1:n, n a parameter of the model (a structural one)"
    parameter Integer n = 3;
    parameter Real w[n] = {1, 2, 3};
    Real y;
  algorithm
    y := 0;
    for i in 1:n loop
      y := y + w[i] * time;
    end for;
  end ForParameterRange;
end Ch11;
