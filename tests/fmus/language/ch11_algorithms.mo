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

  model WhileStatement "a while loop in an algorithm section" // unsupported: 'while' loop
    Real y;
    Real t;
  algorithm
    t := 1;
    y := 0;
    while t < 4 loop
      y := y + t;
      t := t + 1;
    end while;
  end WhileStatement;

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
end Ch11;
