/* strata — the device's vector width, as the kernels that hold state in registers use it.
 *
 * ST_ROW_W lanes: 16 on 512-bit vector units, 8 on 256-bit ones (the host passes -DST_ROW_W from
 * CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT, or STRATA_VECTOR_WIDTH). The exact method composites a tile
 * row as 16 / ST_ROW_W segments of this many lanes; setup works on blocks of this many triangles.
 * Every lane does the same operations at either width: the same bits. */
#ifndef STRATA_LANES_CL
#define STRATA_LANES_CL
#include "common.cl"
#pragma OPENCL EXTENSION cl_khr_fp64 : enable

/* Whether any lane of a mask is set: a reduction PoCL compiles to a few vector ors, where its
 * any() tests the lanes one by one. */
inline int any_lane8(int8 m) {
  int4 b = m.lo | m.hi;
  int2 c = b.lo | b.hi;
  return (c.x | c.y) < 0;
}
inline int any_lane(int16 m) { return any_lane8(m.lo | m.hi); }
#define any_lane16 any_lane

#ifndef ST_ROW_W
#define ST_ROW_W 16
#endif
#if ST_ROW_W == 8
#define XF float8
#define XI int8
#define XU uint8
#define XD double8
#define X_(name) name##8
#define XLANES ((int8)(0, 1, 2, 3, 4, 5, 6, 7))
#define X_CONV_FLOAT convert_float8
#define X_CONV_INT convert_int8
#define X_CONV_DOUBLE convert_double8
#define X_AS_UINT as_uint8
/* base[9·prim[i]] in lane i (one coordinate of each lane's triangle, 9 floats a triangle; the
 * offset in size_t: 9·prim passes 2^32 from 477M triangles on): loads inserted into a vector (a
 * vector load of values just stored one by one would stall on store forwarding) */
#define X_AT(i) base[9 * (size_t)prim[i]]
inline float8 x_gather(__global const float* base, const uint* prim) {
  return (float8)(X_AT(0), X_AT(1), X_AT(2), X_AT(3), X_AT(4), X_AT(5), X_AT(6), X_AT(7));
}
#define X_VLOAD vload8
#define X_VSTORE vstore8
#elif ST_ROW_W == 16
#define XF float16
#define XI int16
#define XU uint16
#define XD double16
#define X_(name) name##16
#define XLANES LANES16
#define X_CONV_FLOAT convert_float16
#define X_CONV_INT convert_int16
#define X_CONV_DOUBLE convert_double16
#define X_AS_UINT as_uint16
#define X_AT(i) base[9 * (size_t)prim[i]]
inline float16 x_gather(__global const float* base, const uint* prim) {
  return (float16)(X_AT(0), X_AT(1), X_AT(2), X_AT(3), X_AT(4), X_AT(5), X_AT(6), X_AT(7), X_AT(8), X_AT(9),
                   X_AT(10), X_AT(11), X_AT(12), X_AT(13), X_AT(14), X_AT(15));
}
#define X_VLOAD vload16
#define X_VSTORE vstore16
#else
#error "ST_ROW_W must be 8 or 16"
#endif
#undef X_AT

/* Lane i of a vector (in private memory). */
#define X_LANE_F(v, i) (((const float*)&(v))[i])
#define X_LANE_I(v, i) (((const int*)&(v))[i])
#define X_LANE_U(v, i) (((const uint*)&(v))[i])

#endif
