/* C code of Ch12.cubicHeader (ch12_functions.mo): found through IncludeDirectory = "modelica://Ch12/Resources/Include". */
#ifndef CH12_EXTERNAL_H
#define CH12_EXTERNAL_H
static double ch12_cube(double x) { return x * x * x; }
#endif
