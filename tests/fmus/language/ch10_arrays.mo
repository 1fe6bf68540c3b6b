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
    y = size(A, 1) * 10 + size(A, 2) + ndims(A) * 100 + time;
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

  model CrossTranspose "cross(), transpose(), identity(), outerProduct()"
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

  model Concatenation "cat(), [a, b] and [a; b] concatenation, matrix literals with variables"
    Real v[4];
    Real M[2, 2];
    Real N[2, 2];
    Real W[2, 2];
    Real R[1, 3];
    Real Z[3, 2];
  equation
    v = cat(1, {1, 2}, {3, time});
    M = [{1, 2}, {3, time}];
    N = [1, 2; 3, time];
    W = cat(2, {{1}, {2}}, {{3}, {time}});
    R = [1, 2, time];
    Z = [N; {{5, 6 * time}}];
  end Concatenation;

  model SkewSymmetric "skew() turns a cross product into a rotation; symmetric(), diagonal()"
    parameter Real w[3] = {0, 0, 1};
    Real x[3](start = {1, 0, 0}, each fixed = true);
    Real S[2, 2];
    Real D[2, 2] = diagonal({time, 2});
  equation
    der(x) = skew(w) * x;
    S = symmetric([1, time; 5, 2]);
  end SkewSymmetric;

  model MatrixProducts "matrix-matrix, matrix-vector, vector-matrix and vector-vector products"
    Real M[2, 2];
    Real P[2, 2];
    Real y[2];
    Real z[2];
    Real d;
  equation
    M = [1, time; 0, 1];
    P = M * transpose(M);
    y = M * {1, 1};
    z = {1, 1} * M;
    d = {1, 2} * {3, time};
  end MatrixProducts;

  model MatrixSlices "rows, columns and blocks of a matrix"
    Real M[2, 3];
    Real r[3];
    Real c[2];
    Real B[2, 2];
    Real s;
  equation
    M = [1, 2, 3; 4, 5, time];
    r = M[2, :];
    c = M[:, 3];
    B = M[1:2, 2:3];
    s = sum(M[2, 2:3]);
  end MatrixSlices;

  model MatrixConstructors "fill, zeros, ones of matrices, identity and linspace in equations"
    Real F[2, 2];
    Real Z[2, 3];
    Real L[3];
  equation
    F = fill(time, 2, 2) + identity(2);
    Z = zeros(2, 3) + 2 * ones(2, 3);
    L = linspace(0, time, 3);
  end MatrixConstructors;

  model CrossSize "cross() of 2-vectors"
    Real c[3];
  equation
    c = cross({1, 2}, {time, 1}); // invalid: 3-vectors
  end CrossSize;

  model CatSize "blocks of different heights side by side"
    Real M[2, 3];
  equation
    M = cat(2, {{1, 2}, {3, 4}}, {{time}}); // invalid: do not match for concatenation
  end CatSize;

  model MatrixRows "rows of a matrix literal with different numbers of columns"
    Real M[2, 2];
  equation
    M = [1, time; 3]; // invalid: different numbers of columns
  end MatrixRows;

  model ProductSize "a 2x2 matrix times a 3-vector"
    parameter Real A[2, 2] = [0, 1; -1, 0];
    Real y[2];
  equation
    y = A * {1, 2, time}; // invalid: do not match for a product
  end ProductSize;

  model ArrayModifier "a whole-array modifier on a component"
    model Sensor
      parameter Real e[3] = {0, 0, 1};
      Real y = e[1] + 2 * e[2] + 3 * e[3] + time;
    end Sensor;
    Sensor s(e = {1, 0, 0});
  end ArrayModifier;

  model ArrayOfComponents "an array of components with a whole-array modifier and 'each'"
    model Lag
      parameter Real T = 1;
      parameter Real g[2] = {1, 1};
      Real y(start = 0, fixed = true);
    equation
      T * der(y) = g[1] + g[2] - y;
    end Lag;
    Lag f[3](T = {0.1, 0.2, 0.5}, each g = {1, 2}), h[2](g = {{1, 0}, {0, 2}});
  end ArrayOfComponents;

  model ArrayModifierSize "two values for three components"
    model Lag
      parameter Real T = 1;
      Real y(start = 0, fixed = true);
    equation
      T * der(y) = 1 - y;
    end Lag;
    Lag f[3](T = {0.1, 0.2}); // invalid: its value lists 2
  end ArrayModifierSize;

  model ArrayOfRecords "elements of an array of records, one by one"
    record P
      Real a;
      Real b;
    end P;
    P rs[2];
    Real y;
  equation
    rs[1] = P(time, 1);
    rs[2].a = 2;
    rs[2].b = 3 * time;
    y = rs[1].a + rs[2].b;
  end ArrayOfRecords;

  model ElementOutOfRange "an element beyond the array of components"
    record P
      Real a;
    end P;
    P rs[2];
  equation
    rs[1].a = time;
    rs[2].a = 1;
    rs[3].a = 2; // invalid: outside rs
  end ElementOutOfRange;

  model SizeMismatch "three values for two elements"
    Real x[2](each start = 1, each fixed = true);
  equation
    der(x) = {1, 2, 3}; // invalid: do not match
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
  model OpenArrayParameter "open sizes k[:] fixed by the binding, by a modifier of a component or an extends, with each"
    block Gains
      parameter Real k[:] = {1};
      input Real u;
      output Real y[size(k, 1)];
    equation
      y = k * u;
    end Gains;
    block Triple
      extends Gains(k = {1, 2, 3});
    end Triple;
    parameter Real k[:] = {1, 2, 3, 4};
    parameter Integer n = size(k, 1);
    Real y[n];
    Real s;
    Gains g(k = {1, 2, 3}), h, f(k = k), e[2](each k = {1, 2});
    Triple t;
  equation
    y = k * time;
    s = sum(y);
    g.u = time;
    h.u = 2 * time;
    f.u = time;
    e.u = {time, 2 * time};
    t.u = 3 * time;
  end OpenArrayParameter;
  model ComponentArrayMembers "g.y of an array of components is {g[1].y, g[2].y, g[3].y}, in equations and connect()"
    block Gain
      parameter Real k = 1;
      input Real u;
      output Real y;
    equation
      y = k * u;
    end Gain;
    connector RealInput = input Real;
    connector RealOutput = output Real;
    block Amp
      parameter Real k = 1;
      RealInput u;
      RealOutput y;
    equation
      y = k * u;
    end Amp;
    Gain g[3](k = {1, 2, 3}), h[2](k = {4, 5});
    Amp a[2](k = {2, 3}), b[2];
    Real y;
    Real z[2];
    RealOutput out[2];
  equation
    for i in 1:3 loop
      g[i].u = time;
    end for;
    y = sum(g.y);
    h.u = fill(time, 2);
    z = h.y;
    a[1].u = time;
    a[2].u = time;
    connect(a.y, b.u);
    connect(b.y, out);
  end ComponentArrayMembers;

  model ArrayComprehension "constructors with iterators; {e for i in I, j in J} has size [size(J), size(I)]"
    Real v[4] = {i * time for i in 1:4};
    Real m[2, 3] = {i + j * time for i in 1:3, j in 1:2};
    parameter Real p[2, 3] = {10 * i + j for i in 1:3, j in 1:2};
    Real s = sum(v) + sum(m);
  end ArrayComprehension;

  model BooleanArray "a reduction over an if-expression of Booleans, in a binding"
    Boolean b[3] = {time > 0.2, time > 0.4, time > 0.6};
    Integer n = sum(if b[i] then 1 else 0 for i in 1:3);
  end BooleanArray;
  model CatDiag "cat, diagonal, identity, transpose, ndims, scalar, vector and matrix in equations"
    Real v[4];
    Real d[2, 2];
    Real e[2, 2];
    Real s;
    Real w[3];
    Real c[2, 1];
  equation
    v = cat(1, {time, 1}, {2, 3});
    d = diagonal({time, 2});
    e = identity(2) * time + transpose([1, 2; 3, 4]);
    s = ndims(d) + scalar({{time}});
    w = vector([1; 2; time]);
    c = matrix({time, 3});
  end CatDiag;

  model ScalarSize "scalar() of an array with more than one element"
    Real s;
  equation
    s = scalar({time, 1}); // invalid: size 1 in every dimension
  end ScalarSize;

  model ShapeAtEquation "a mismatch the front end finds is reported at the equation"
    model Sub
      Real v[3] = {time, 1, 2};
    end Sub;
    Sub sub;
    Real d[2, 2];
  equation
    d = sub.v; // invalid: do not match in an equation
  end ShapeAtEquation;

  model UnknownFunction "a library function called with no library loaded"
    Real A[2, 2] = [1, time; 0, 2];
    Real x[2];
  equation
    x = Modelica.Math.Matrices.solve(A, {1, 2}); // invalid: 'Modelica.Math.Matrices.solve' is unknown
  end UnknownFunction;
  model OpenSizeFromFunction "an open size whose value is a function's result"
    function ones3
      output Real y[3];
    algorithm
      y := {1, 1, 1};
    end ones3;
    parameter Real k[:] = ones3(); // unsupported: the size of its value is not known
    Real y = sum(k) * time;
  end OpenSizeFromFunction;

  model OpenSizeWithoutValue "an open size with nothing to take it from"
    parameter Real k[:]; // invalid: no value to take the size from
    Real y = time;
  end OpenSizeWithoutValue;
  model WholeArrayOfRecords "an array of records equated as a whole beside its elements"
    record P
      Real a;
      Real b;
    end P;
    P rs[2], qs[2];
  equation
    rs[1].a = time;
    rs[1].b = 2;
    rs[2].a = 1;
    rs[2].b = 3 * time;
    qs = rs;
  end WholeArrayOfRecords;
  model WholeArrayInExpression "an array whose elements are addressed, used whole in an expression"
    record P
      Real a;
    end P;
    P rs[2];
    Real s;
  equation
    rs[1].a = time;
    rs[2].a = 1;
    s = sum(rs.a) + size(rs, 1); // unsupported: used as a whole
  end WholeArrayInExpression;
  block OpenGains "helper: gains of an open size"
    parameter Real k[:] = {1};
    input Real u;
    output Real y[size(k, 1)];
  equation
    y = k * u;
  end OpenGains;

  model NestedOpenSize "an open size given by a modifier two levels up"
    model Outer
      OpenGains g;
    end Outer;
    Outer o(g(k = {1, 2}));
  equation
    o.g.u = time;
  end NestedOpenSize;
  model DeepOpenSize "an open size given three levels up by a parameter, the declaration's own value overridden"
    model Mid
      OpenGains g(k = {5});
    end Mid;
    model Top
      Mid m;
    end Top;
    parameter Real kk[3] = {1, 2, 3};
    Top t(m(g(k = kk)));
  equation
    t.m.g.u = time;
  end DeepOpenSize;
  model NestedOpenSizeArray "open sizes given two levels up, to each element of an array of components"
    model Outer
      OpenGains g;
    end Outer;
    Outer o[2](g(k = {{1, 2}, {3, 4}}));
  equation
    o[1].g.u = time;
    o[2].g.u = 2 * time;
  end NestedOpenSizeArray;
  model ElementsInBindings "declaration equations that read elements of arrays of components and of records"
    record Gain
      Real k;
    end Gain;
    model Decay
      parameter Real k = 1;
      Real x(start = 1, fixed = true);
    equation
      der(x) = -k * x;
    end Decay;
    parameter Gain g[2] = {Gain(k = 1), Gain(k = 2)};
    Decay d[2](each k = 2);
    Real y = d[1].x + d[2].x;
    Real z = g[1].k * time + g[2].k;
  end ElementsInBindings;
end Ch10;
