/* Drives BipedWalker.so for the leak check (test_fmu_leaks.py runs it under valgrind): many
   instantiate/free cycles, the failure paths of fmi2Instantiate, and full runs of two instances
   at once with misuse, a fall (fmi2Discard), a failed initialization, fmi2Reset and fmi2Terminate.
   Usage: leak_check BINARY RESOURCE_URI GUID CYCLES */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

static int messages = 0;
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
  (void)env, (void)name, (void)status, (void)category, (void)message;
  ++messages;
}

#define LOAD(f)                                       \
  f##TYPE* f = (f##TYPE*)dlsym(lib, #f);              \
  if (!f) {                                           \
    fprintf(stderr, "missing symbol %s\n", #f);       \
    return 2;                                         \
  }
#define CHECK(cond)                                                    \
  if (!(cond)) {                                                       \
    fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
    return 1;                                                          \
  }

/* Value references, from modelDescription.xml at compile time. */
#if !defined(VR_R1) || !defined(VR_TAU3) || !defined(VR_Q1) || !defined(VR_CONTROLLER)
#error "compile with -DVR_R1=... -DVR_TAU3=... -DVR_Q1=... -DVR_CONTROLLER=..."
#endif

int main(int argc, char** argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: %s BINARY RESOURCE_URI GUID CYCLES\n", argv[0]);
    return 2;
  }
  const char *uri = argv[2], *guid = argv[3];
  const int cycles = atoi(argv[4]);
  void* lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    fprintf(stderr, "%s\n", dlerror());
    return 2;
  }
  LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
  LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2SetReal) LOAD(fmi2GetReal) LOAD(fmi2SetInteger)
  LOAD(fmi2Terminate) LOAD(fmi2Reset) LOAD(fmi2GetBooleanStatus)

  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  for (int i = 0; i < cycles; ++i) {
    fmi2Component c = fmi2Instantiate("cycle", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
    CHECK(c != NULL);
    fmi2FreeInstance(c);
  }
  /* failure paths (exceptions inside fmi2Instantiate) */
  CHECK(!fmi2Instantiate("bad", fmi2CoSimulation, "{nope}", uri, &cb, fmi2False, fmi2False));
  CHECK(!fmi2Instantiate("bad", fmi2ModelExchange, guid, uri, &cb, fmi2False, fmi2False));
  CHECK(!fmi2Instantiate("bad", fmi2CoSimulation, guid, "file:///nonexistent/dir", &cb, fmi2False, fmi2False));
  CHECK(!fmi2Instantiate("bad", fmi2CoSimulation, guid, "file:///bad%zz", &cb, fmi2False, fmi2False));

  const fmi2ValueReference r1 = VR_R1, tau3 = VR_TAU3, q1 = VR_Q1, controller = VR_CONTROLLER, unknown = 999;
  for (int round = 0; round < 3; ++round) {
    fmi2Component a = fmi2Instantiate("a", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2True);
    fmi2Component b = fmi2Instantiate("b", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2True);
    CHECK(a && b);
    const fmi2Integer pbc = 2;
    CHECK(fmi2SetInteger(b, &controller, 1, &pbc) == fmi2OK);
    for (int k = 0; k < 2; ++k) {
      fmi2Component c = k ? b : a;
      CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK);
      CHECK(fmi2EnterInitializationMode(c) == fmi2OK);
    }
    /* a failed initialization, then the fix */
    const fmi2Real bad_gain = -1.0, good_gain = 200.0;
    CHECK(fmi2SetReal(a, &r1, 1, &bad_gain) == fmi2OK);
    CHECK(fmi2ExitInitializationMode(a) == fmi2Error);
    CHECK(fmi2SetReal(a, &r1, 1, &good_gain) == fmi2OK);
    CHECK(fmi2ExitInitializationMode(a) == fmi2OK && fmi2ExitInitializationMode(b) == fmi2OK);

    const fmi2Real nan = NAN, push = -150.0;
    CHECK(fmi2SetReal(b, &tau3, 1, &push) == fmi2OK);  /* b falls within a few ms: fmi2Discard */
    fmi2Status st = fmi2OK;
    fmi2Real value;
    for (int k = 0; k < 150; ++k) {
      const double t = k * 1e-3;
      CHECK(fmi2DoStep(a, t, 1e-3, fmi2True) == fmi2OK);
      if (st == fmi2OK) st = fmi2DoStep(b, t, 1e-3, fmi2True);
      CHECK(fmi2GetReal(a, &q1, 1, &value) == fmi2OK);
      /* misuse: all refused with a message */
      CHECK(fmi2GetReal(a, &unknown, 1, &value) == fmi2Error);
      CHECK(fmi2SetReal(a, &tau3, 1, &nan) == fmi2Error);
      CHECK(fmi2DoStep(a, t + 1e-3, 0.0, fmi2True) == fmi2Error);
      CHECK(fmi2SetReal(a, &r1, 1, &good_gain) == fmi2Error);
    }
    fmi2Boolean terminated = fmi2False;
    CHECK(st == fmi2Discard && fmi2GetBooleanStatus(b, fmi2Terminated, &terminated) == fmi2OK && terminated);
    CHECK(fmi2DoStep(b, 0.5, 1e-3, fmi2True) == fmi2Error);
    CHECK(fmi2Terminate(b) == fmi2OK);
    /* a: terminate, reset, run again */
    CHECK(fmi2Terminate(a) == fmi2OK && fmi2Reset(a) == fmi2OK);
    CHECK(fmi2EnterInitializationMode(a) == fmi2OK && fmi2ExitInitializationMode(a) == fmi2OK);
    for (int k = 0; k < 50; ++k) CHECK(fmi2DoStep(a, k * 1e-3, 1e-3, fmi2True) == fmi2OK);
    if (round == 2) {  /* freed without fmi2Terminate */
      fmi2FreeInstance(b);
      fmi2FreeInstance(a);
    } else {
      fmi2FreeInstance(a);
      fmi2FreeInstance(b);
    }
  }
  dlclose(lib);
  printf("leak_check: %d cycles, %d log messages\n", cycles, messages);
  return 0;
}
