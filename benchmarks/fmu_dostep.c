/* fmu_dostep.c: an FMU's binary driven through its FMI functions alone, for callgrind
 * (benchmarks/fmu_instructions.py): instantiate, set the rotor speed, then N doStep calls of
 * 1 ms. No FMPy, no Python: the instructions are the FMU's own and libm's.
 *
 *   fmu_dostep FMI(2|3) BINARY.so STEPS ROTOR_SPEED_VALUE_REFERENCE */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"
#include "fmi3Functions.h"

int main(int argc, char **argv)
{
    const double rotor_rad_s = 1047.1975511965977, step_s = 1e-3; /* 10000 rpm */
    void *so;
    long n, i;
    unsigned int vr;
    if (argc != 5) {
        fputs("usage: fmu_dostep 2|3 BINARY.so STEPS ROTOR_VR\n", stderr);
        return 2;
    }
    so = dlopen(argv[2], RTLD_NOW);
    if (!so) {
        fprintf(stderr, "%s\n", dlerror());
        return 1;
    }
    n = atol(argv[3]);
    vr = (unsigned int)atoi(argv[4]);
    if (atoi(argv[1]) == 2) {
        fmi2Component c = ((fmi2InstantiateTYPE *)dlsym(so, "fmi2Instantiate"))("x", fmi2CoSimulation, NULL, "", NULL,
                                                                                  fmi2False, fmi2False);
        fmi2DoStepTYPE *step = (fmi2DoStepTYPE *)dlsym(so, "fmi2DoStep");
        if (!c) return 1;
        ((fmi2SetupExperimentTYPE *)dlsym(so, "fmi2SetupExperiment"))(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
        ((fmi2EnterInitializationModeTYPE *)dlsym(so, "fmi2EnterInitializationMode"))(c);
        ((fmi2SetRealTYPE *)dlsym(so, "fmi2SetReal"))(c, &vr, 1, &rotor_rad_s);
        ((fmi2ExitInitializationModeTYPE *)dlsym(so, "fmi2ExitInitializationMode"))(c);
        for (i = 0; i < n; ++i)
            if (step(c, (double)i * step_s, step_s, fmi2True) != fmi2OK) return 1;
        ((fmi2FreeInstanceTYPE *)dlsym(so, "fmi2FreeInstance"))(c);
    } else {
        fmi3Instance c = ((fmi3InstantiateCoSimulationTYPE *)dlsym(so, "fmi3InstantiateCoSimulation"))(
            "x", NULL, "", fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0, NULL, NULL, NULL);
        fmi3DoStepTYPE *step = (fmi3DoStepTYPE *)dlsym(so, "fmi3DoStep");
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        if (!c) return 1;
        ((fmi3EnterInitializationModeTYPE *)dlsym(so, "fmi3EnterInitializationMode"))(c, fmi3False, 0.0, 0.0, fmi3False, 0.0);
        ((fmi3SetFloat64TYPE *)dlsym(so, "fmi3SetFloat64"))(c, &vr, 1, &rotor_rad_s, 1);
        ((fmi3ExitInitializationModeTYPE *)dlsym(so, "fmi3ExitInitializationMode"))(c);
        for (i = 0; i < n; ++i)
            if (step(c, (double)i * step_s, step_s, fmi3True, &event, &terminate, &early, &last) != fmi3OK) return 1;
        ((fmi3FreeInstanceTYPE *)dlsym(so, "fmi3FreeInstance"))(c);
    }
    return 0;
}
