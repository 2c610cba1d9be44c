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
/* base[at[i]] in lane i: loads inserted into a vector (a vector load of values just stored one
 * by one would stall on store forwarding) */
inline float8 x_gather(__global const float* base, const uint* at) {
  return (float8)(base[at[0]], base[at[1]], base[at[2]], base[at[3]], base[at[4]], base[at[5]], base[at[6]],
                  base[at[7]]);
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
inline float16 x_gather(__global const float* base, const uint* at) {
  return (float16)(base[at[0]], base[at[1]], base[at[2]], base[at[3]], base[at[4]], base[at[5]], base[at[6]],
                   base[at[7]], base[at[8]], base[at[9]], base[at[10]], base[at[11]], base[at[12]], base[at[13]],
                   base[at[14]], base[at[15]]);
}
#define X_VLOAD vload16
#define X_VSTORE vstore16
#else
#error "ST_ROW_W must be 8 or 16"
#endif

/* Lane i of a vector (in private memory). */
#define X_LANE_F(v, i) (((const float*)&(v))[i])
#define X_LANE_I(v, i) (((const int*)&(v))[i])
#define X_LANE_U(v, i) (((const uint*)&(v))[i])

#endif
