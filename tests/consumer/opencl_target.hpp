// A queue made with clCreateCommandQueueWithProperties (opencl_target.cpp, OpenCL target 3.0)
// handed to strata; 0 on success.
#pragma once

#include <CL/cl.h>

int render_on_queue_with_properties(cl_device_id device);
