// Specification 4.5.1: a short class definition may give an array type; the parser does not read it.
model ArrayType "a vector type used for a declaration"
  type Vec3 = Real[3]; // unsupported: an array type
  Vec3 v = {1, 2, time};
end ArrayType;
