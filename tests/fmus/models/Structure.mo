// Parameters that fix sizes, ranges and branches (structural) next to ordinary ones.
package Structure
  model Decays
    parameter Integer n = 2;
    Real x[n](each start = 1, each fixed = true);
  equation
    for i in 1:n loop
      der(x[i]) = -i * x[i];
    end for;
  end Decays;

  model Sized "N sizes f.x through a modifier, and is also read as a value"
    parameter Integer N = 3;
    parameter Boolean fast = true;
    parameter Real h = 1 / N;
    parameter Real k = 2;
    Decays f(n = N);
    Real y;
  equation
    if fast then
      y = k * h * time;
    else
      y = 0;
    end if;
  end Sized;
end Structure;
