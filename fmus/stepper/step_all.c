/*
 * step_all: one C loop over many FMI 2.0 Co-Simulation instances of one FMU.
 *
 * For each instance i it calls, through the FMU's own entry points (passed in as function
 * pointers, so any FMI 2.0 FMU loaded by fmpy works), exactly what the Python loop of
 * pvcosim.houses.fmu_set.HouseFmuSet.step calls:
 *
 *     fmi2SetReal(c[i], vr_in, n_in, in + i * n_in)
 *     fmi2DoStep(c[i], t, h, fmi2True)
 *     fmi2GetReal(c[i], vr_out, n_out, out + i * n_out)
 *
 * and stops at the first call whose status is worse than fmi2Warning. Calling the FMI API from
 * C instead of through ctypes removes about 2-3 us of Python per instance and step
 * (docs/stack_notes.md: ~0.02 us per instance for the loop itself).
 *
 * Returns -1 when every instance stepped, else the index of the failing instance, with the
 * failing call (0 SetReal, 1 DoStep, 2 GetReal) in *failed_call and its status in *status.
 */
#include <stddef.h>

#include "fmi2FunctionTypes.h"

#if defined(_WIN32)
#define STEP_ALL_EXPORT __declspec(dllexport)
#else
#define STEP_ALL_EXPORT __attribute__((visibility("default")))
#endif

STEP_ALL_EXPORT long step_all(fmi2SetRealTYPE *set_real, fmi2DoStepTYPE *do_step,
                              fmi2GetRealTYPE *get_real, fmi2Component *components, size_t n,
                              const fmi2ValueReference *vr_in, size_t n_in, const fmi2Real *in,
                              const fmi2ValueReference *vr_out, size_t n_out, fmi2Real *out,
                              fmi2Real t, fmi2Real h, int *failed_call, int *status)
{
    for (size_t i = 0; i < n; i++) {
        fmi2Status s = set_real(components[i], vr_in, n_in, in + i * n_in);
        if (s > fmi2Warning) {
            *failed_call = 0;
            *status = (int)s;
            return (long)i;
        }
        s = do_step(components[i], t, h, fmi2True);
        if (s > fmi2Warning) {
            *failed_call = 1;
            *status = (int)s;
            return (long)i;
        }
        s = get_real(components[i], vr_out, n_out, out + i * n_out);
        if (s > fmi2Warning) {
            *failed_call = 2;
            *status = (int)s;
            return (long)i;
        }
    }
    return -1;
}
