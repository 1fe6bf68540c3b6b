// Specification chapter 10: arrays.
package Ch10
  model Slices "slices and ranges of a state vector"
    Real x[4](each start = 1, each fixed = true);
    Real s;
  equation
    der(x[1:2]) = -x[1:2];
    der(x[3:4]) = -2 * x[3:4];
    s = sum(x);
  end Slices;

  model Reductions "sum, product, min, max with iterators and on arrays"
    Real x(start = 1, fixed = true);
    Real s;
    Real p;
    Real m;
    Real n;
  equation
    der(x) = -x;
    s = sum(i * x for i in 1:3);
    p = product({1, 2, 3}) * x;
    m = max({x, 2 * x, 0.1});
    n = min(i * x for i in 1:3);
  end Reductions;

  model Constructors "fill, zeros, ones, linspace, array constructors"
    parameter Real a[3] = fill(2, 3);
    parameter Real z[2] = zeros(2);
    parameter Real o[2] = ones(2);
    parameter Real l[5] = linspace(0, 1, 5);
    Real y;
  equation
    y = sum(a) + sum(z) + sum(o) + l[4] + time;
  end Constructors;

  model SizeNdims "size() and ndims() of declared arrays"
    parameter Real A[2, 3] = fill(1, 2, 3);
    Real y;
  equation
    y = size(A, 1) * 10 + size(A, 2) + ndims(A) * 100 + time; // unsupported: ndims
  end SizeNdims;

  model MatrixVector "a matrix literal times a vector: a harmonic oscillator"
    parameter Real A[2, 2] = [0, 1; -1, 0];
    Real x[2](start = {1, 0}, each fixed = true);
  equation
    der(x) = A * x;
  end MatrixVector;

  model MatrixParameter "matrix times vector with a matrix given as nested braces"
    parameter Real A[2, 2] = {{0, 1}, {-4, 0}};
    Real x[2](start = {1, 0}, each fixed = true);
  equation
    der(x) = A * x;
  end MatrixParameter;

  model CrossTranspose "cross(), transpose(), identity(), outerProduct()" // unsupported: array shapes
    Real a[3] = {time, 0, 0};
    Real b[3] = {0, 1, 0};
    Real c[3];
    Real T[2, 2];
    Real I3[3, 3];
    Real O[2, 2];
  equation
    c = cross(a, b);
    T = transpose({{1, 2}, {3, 4 + time}});
    I3 = identity(3);
    O = outerProduct({1, 2}, {time, 1});
  end CrossTranspose;

  model Concatenation "cat() and [a, b] concatenation" // unsupported: array shapes
    Real v[4];
    Real w[4];
  equation
    v = cat(1, {1, 2}, {3, time});
    w = [{1, 2}; {3, time}] * {1, 1} * 0 + {1, 2, 3, time};
  end Concatenation;

  model ArrayModifier "a whole-array modifier on a component" // unsupported: subscripted references
    model Sensor
      parameter Real e[3] = {0, 0, 1};
      Real y = e[1] + 2 * e[2] + 3 * e[3] + time;
    end Sensor;
    Sensor s(e = {1, 0, 0});
  end ArrayModifier;

  model SizeMismatch "three values for two elements" // invalid: do not match
    Real x[2](each start = 1, each fixed = true);
  equation
    der(x) = {1, 2, 3};
  end SizeMismatch;

  model OutOfBounds "an index beyond the declared size"
    Real x[2];
  equation
    x[1] = time;
    x[3] = 1; // invalid: 3
  end OutOfBounds;

  model NonIntegerDimension "a dimension must be an Integer"
    parameter Real n = 2.5;
    Real x[n]; // invalid: whole number
  equation
    x = fill(time, 2);
  end NonIntegerDimension;
end Ch10;
