/* Calls an FMI 2.0 importer must not make, made on a generated FMU (its source included
 * here: FMU_SOURCE), each checked for fmi2Error and its logged message; and random call
 * sequences checked against the standard's tables of the functions allowed in each state
 * (FMI 2.0 §3.2.3, Model Exchange, and §4.2.4, Co-Simulation), transcribed below on their
 * own, not taken from the FMU.
 *
 *   fmu_calls misuse              the fixed scenarios; prints "ok N" or the first failure
 *   fmu_calls random SEED COUNT   COUNT random sequences from SEED; "ok N calls" or the first
 *                                 call whose status disagrees with the table
 *
 * Built with gcc -std=c99 -Wall -Wextra -Wpedantic -Werror by testkit::fmu_calls (used by
 * compiler/tests/fmu_calls.rs and the fuzzer). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include FMU_SOURCE

/* ---- the logger: every message kept, the last one at hand ---- */

static char last_message[1024];
static fmi2Status last_status;
static int messages;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env;
    (void)name;
    (void)category;
    va_start(ap, message);
    vsnprintf(last_message, sizeof(last_message), message, ap);
    va_end(ap);
    last_status = status;
    messages++;
}

static void *alloc(size_t n, size_t size) { return calloc(n, size); }

static const fmi2CallbackFunctions callbacks = { logger, alloc, free, NULL, NULL };

static void forget(void)
{
    last_message[0] = '\0';
    last_status = fmi2OK;
    messages = 0;
}

/* ---- the fixed scenarios ---- */

static int failures, checks;

/* `status` must be fmi2Error with a logged error containing `expect`. */
static void refused(const char *what, fmi2Status status, const char *expect)
{
    checks++;
    if (status != fmi2Error) {
        printf("FAIL %s: status %d, not fmi2Error\n", what, (int)status);
        failures++;
    } else if (messages == 0 || last_status != fmi2Error || strstr(last_message, expect) == NULL) {
        printf("FAIL %s: logged \"%s\", not an error containing \"%s\"\n", what, last_message, expect);
        failures++;
    }
    forget();
}

static void accepted(const char *what, fmi2Status status)
{
    checks++;
    if (status != fmi2OK && status != fmi2Warning) {
        printf("FAIL %s: status %d (%s), not fmi2OK\n", what, (int)status, last_message);
        failures++;
    }
    forget();
}

static fmi2Component make(fmi2Type type)
{
    fmi2Component c = fmi2Instantiate("calls", type, FMU_GUID, "", &callbacks, fmi2False, fmi2False);
    if (c == NULL) {
        printf("FAIL: fmi2Instantiate(%d) gave NULL: %s\n", (int)type, last_message);
        exit(1);
    }
    return c;
}

static fmi2Component running(fmi2Type type, double start, int stop_defined, double stop)
{
    fmi2Component c = make(type);
    accepted("fmi2SetupExperiment", fmi2SetupExperiment(c, fmi2False, 0.0, start, stop_defined, stop));
    accepted("fmi2EnterInitializationMode", fmi2EnterInitializationMode(c));
    accepted("fmi2ExitInitializationMode", fmi2ExitInitializationMode(c));
    if (type == fmi2ModelExchange) accepted("fmi2EnterContinuousTimeMode", fmi2EnterContinuousTimeMode(c));
    return c;
}

static double last_time(fmi2Component c)
{
    fmi2Real t = -1.0;
    accepted("fmi2GetRealStatus", fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t));
    return t;
}

static void misuse(void)
{
    const double nan = strtod("nan", NULL), inf = strtod("inf", NULL);
    fmi2Real x[FMU_NX + 1], v[2] = { 0.0, 0.0 };
    fmi2ValueReference r = 0;
    fmi2Component c;
    memset(x, 0, sizeof(x));

    /* fmi2Instantiate's arguments */
    checks++;
    if (fmi2Instantiate("calls", (fmi2Type)7, FMU_GUID, "", &callbacks, fmi2False, fmi2False) != NULL ||
        strstr(last_message, "fmuType") == NULL) {
        printf("FAIL fmuType 7 accepted (or no message: \"%s\")\n", last_message);
        failures++;
    }
    forget();
    checks++;
    if (fmi2Instantiate(NULL, fmi2CoSimulation, FMU_GUID, "", &callbacks, fmi2False, fmi2False) != NULL ||
        strstr(last_message, "instance name") == NULL) {
        printf("FAIL a NULL instance name accepted (or no message: \"%s\")\n", last_message);
        failures++;
    }
    forget();
    checks++;
    if (fmi2Instantiate("", fmi2CoSimulation, FMU_GUID, "", &callbacks, fmi2False, fmi2False) != NULL) {
        printf("FAIL an empty instance name accepted\n");
        failures++;
    }
    forget();

    /* Model Exchange: derivatives before initialization ends, then in the wrong interface */
    c = make(fmi2ModelExchange);
    refused("fmi2GetDerivatives when instantiated", fmi2GetDerivatives(c, x, FMU_NX), "not allowed in Instantiated");
    refused("fmi2GetReal when instantiated", fmi2GetReal(c, &r, 0, v), "not allowed in Instantiated");
    accepted("fmi2EnterInitializationMode", fmi2EnterInitializationMode(c));
    refused("fmi2GetDerivatives in initialization", fmi2GetDerivatives(c, x, FMU_NX), "not allowed in Initialization Mode");
    refused("fmi2DoStep on Model Exchange", fmi2DoStep(c, 0.0, 1e-3, fmi2True), "a Co-Simulation function");
    accepted("fmi2ExitInitializationMode", fmi2ExitInitializationMode(c));
    /* now in Event Mode: continuous-time calls wait for fmi2EnterContinuousTimeMode */
    refused("fmi2SetContinuousStates in Event Mode", fmi2SetContinuousStates(c, x, FMU_NX), "not allowed in Event Mode");
    refused("fmi2CompletedIntegratorStep in Event Mode", fmi2CompletedIntegratorStep(c, fmi2True, NULL, NULL), "not allowed in Event Mode");
    accepted("fmi2EnterContinuousTimeMode", fmi2EnterContinuousTimeMode(c));
    refused("fmi2NewDiscreteStates in Continuous-Time Mode", fmi2NewDiscreteStates(c, NULL), "not allowed in Continuous-Time Mode");
#if FMU_NU > 0
    r = FMU_VR_U;
    v[0] = nan;
    refused("fmi2SetReal(input = NaN) in Model Exchange", fmi2SetReal(c, &r, 1, v), "NaN or infinite");
    accepted("fmi2GetDerivatives after the refused input", fmi2GetDerivatives(c, x, FMU_NX));
    {
        int k;
        for (k = 0; k < FMU_NX; k++) {
            checks++;
            if (!isfinite(x[k])) {
                printf("FAIL derivative %d is %g after a refused NaN input\n", k, x[k]);
                failures++;
            }
        }
    }
#endif
#ifdef FMU_VR_P
    r = FMU_VR_P;
    v[0] = 1.0;
    refused("fmi2SetReal(param) in Continuous-Time Mode", fmi2SetReal(c, &r, 1, v), "a tunable param can be set");
    accepted("fmi2EnterEventMode", fmi2EnterEventMode(c));
    v[0] = inf;
    refused("fmi2SetReal(param = inf) in Event Mode", fmi2SetReal(c, &r, 1, v), "NaN or infinite");
    accepted("fmi2EnterContinuousTimeMode", fmi2EnterContinuousTimeMode(c));
#endif
    accepted("fmi2Terminate", fmi2Terminate(c));
    refused("fmi2SetTime after fmi2Terminate", fmi2SetTime(c, 1.0), "not allowed in Terminated");
    accepted("fmi2GetDerivatives after fmi2Terminate (for debugging)", fmi2GetDerivatives(c, x, FMU_NX));
    accepted("fmi2Reset", fmi2Reset(c));
    refused("fmi2GetDerivatives after fmi2Reset", fmi2GetDerivatives(c, x, FMU_NX), "not allowed in Instantiated");
    fmi2FreeInstance(c);

    /* Co-Simulation: Model Exchange calls neither succeed nor move its time */
    c = running(fmi2CoSimulation, 0.5, 0, 0.0);
    refused("fmi2SetTime on Co-Simulation", fmi2SetTime(c, 3.0), "a Model Exchange function");
    refused("fmi2SetContinuousStates on Co-Simulation", fmi2SetContinuousStates(c, x, FMU_NX), "a Model Exchange function");
    refused("fmi2GetDerivatives on Co-Simulation", fmi2GetDerivatives(c, x, FMU_NX), "a Model Exchange function");
    refused("fmi2EnterEventMode on Co-Simulation", fmi2EnterEventMode(c), "a Model Exchange function");
    refused("fmi2NewDiscreteStates on Co-Simulation", fmi2NewDiscreteStates(c, NULL), "a Model Exchange function");
    checks++;
    if (last_time(c) != 0.5) {
        printf("FAIL the time moved to %g\n", last_time(c));
        failures++;
    }
#if FMU_NU > 0
    r = FMU_VR_U;
    v[0] = nan;
    refused("fmi2SetReal(input = NaN)", fmi2SetReal(c, &r, 1, v), "NaN or infinite");
    v[0] = -inf;
    refused("fmi2SetReal(input = -inf)", fmi2SetReal(c, &r, 1, v), "NaN or infinite");
    accepted("fmi2GetReal(input)", fmi2GetReal(c, &r, 1, v));
    checks++;
    if (v[0] != 0.0) {
        printf("FAIL the refused input was set: %g\n", v[0]);
        failures++;
    }
#endif
    accepted("fmi2DoStep after the refused calls", fmi2DoStep(c, 0.5, 1e-3, fmi2True));
    accepted("fmi2Terminate", fmi2Terminate(c));
    refused("fmi2DoStep after fmi2Terminate", fmi2DoStep(c, 0.501, 1e-3, fmi2True), "not allowed in Terminated");
    fmi2FreeInstance(c);

    /* the stop time */
    c = make(fmi2CoSimulation);
    refused("fmi2SetupExperiment with the stop time before the start", fmi2SetupExperiment(c, fmi2False, 0.0, 1.0, fmi2True, 0.5), "stop time");
    refused("fmi2SetupExperiment with a NaN stop time", fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, nan), "stop time");
    fmi2FreeInstance(c);
    c = running(fmi2CoSimulation, 0.0, 1, 0.01);
    accepted("fmi2DoStep to the stop time", fmi2DoStep(c, 0.0, 0.01, fmi2True));
    refused("fmi2DoStep past the stop time", fmi2DoStep(c, 0.01, 1e-3, fmi2True), "after the stop time");
    fmi2FreeInstance(c);

    /* start values */
#if FMU_NX > 0
    c = make(fmi2CoSimulation);
    r = 0;
    v[0] = nan;
    refused("fmi2SetReal(a state's start value = NaN)", fmi2SetReal(c, &r, 1, v), "NaN or infinite");
    fmi2FreeInstance(c);
#endif
#ifdef FMU_VR_P
    c = make(fmi2CoSimulation);
    r = FMU_VR_P;
    v[0] = nan;
    refused("fmi2SetReal(param = NaN)", fmi2SetReal(c, &r, 1, v), "NaN or infinite");
    fmi2FreeInstance(c);
    {
        /* the C API refuses the same */
        FMU_MODEL m;
        FMU_INIT(&m);
        checks += 3;
        if (FMU_SET_PARAM_AT(&m, 0, nan) != -2 || FMU_SET_PARAM_AT(&m, 0, -inf) != -2 || m.p[0] != FMU_DEFAULT_0) {
            printf("FAIL set_param_at accepted NaN or -inf\n");
            failures++;
        }
        if (FMU_SET_PARAM_AT(&m, FMU_NP, 1.0) != -1) {
            printf("FAIL set_param_at accepted an index out of range\n");
            failures++;
        }
#ifdef FMU_N_DELAYS
        /* param 0 is a delay time: it must stay positive */
        checks += 2;
        if (FMU_SET_PARAM_AT(&m, 0, -0.01) != -3 || FMU_SET_PARAM_AT(&m, 0, 0.0) != -3 || m.p[0] != FMU_DEFAULT_0) {
            printf("FAIL set_param_at accepted a delay time of 0 or -0.01\n");
            failures++;
        }
        if (FMU_SET_PARAM_AT(&m, 0, 0.03) != 0 || m.p[0] != 0.03) {
            printf("FAIL set_param_at refused a delay time of 0.03\n");
            failures++;
        }
#endif
    }
#ifdef FMU_N_DELAYS
    c = make(fmi2CoSimulation);
    r = FMU_VR_P;
    v[0] = -0.01;
    refused("fmi2SetReal(delay time = -0.01)", fmi2SetReal(c, &r, 1, v), "delay time zero or negative");
    fmi2FreeInstance(c);
#endif
#endif
    printf(failures == 0 ? "ok %d\n" : "%d failures of %d checks\n", failures == 0 ? checks : failures, checks);
}

/* ---- random sequences against the standard's tables ---- */

enum { S_INST, S_INIT, S_EVENT, S_CONT, S_STEP, S_TERM, S_ERROR };
#define B(s) (1u << (s))
#define ALL (B(S_INST) | B(S_INIT) | B(S_EVENT) | B(S_CONT) | B(S_STEP) | B(S_TERM) | B(S_ERROR))

/* One function: its name, its interface (0 both, 1 Model Exchange, 2 Co-Simulation), the
 * states the standard allows it in, and the state it leads to (-1: unchanged). */
struct call {
    const char *name;
    int only;
    unsigned allowed;
    int next;
};

static const struct call calls[] = {
    { "fmi2SetupExperiment", 0, B(S_INST), -1 },
    { "fmi2EnterInitializationMode", 0, B(S_INST), S_INIT },
    { "fmi2ExitInitializationMode", 0, B(S_INIT), -2 /* Event Mode or Step Complete */ },
    { "fmi2Terminate", 0, B(S_EVENT) | B(S_CONT) | B(S_STEP), S_TERM },
    { "fmi2Reset", 0, ALL, S_INST },
    { "fmi2GetReal", 0, B(S_INIT) | B(S_EVENT) | B(S_CONT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), -1 },
    { "fmi2GetInteger", 0, B(S_INIT) | B(S_EVENT) | B(S_CONT) | B(S_STEP) | B(S_TERM) | B(S_ERROR), -1 },
    { "fmi2SetReal", 0, B(S_INST) | B(S_INIT) | B(S_EVENT) | B(S_CONT) | B(S_STEP), -1 },
    { "fmi2SetDebugLogging", 0, ALL, -1 },
    { "fmi2EnterEventMode", 1, B(S_EVENT) | B(S_CONT), S_EVENT },
    { "fmi2NewDiscreteStates", 1, B(S_EVENT), -1 },
    { "fmi2EnterContinuousTimeMode", 1, B(S_EVENT), S_CONT },
    { "fmi2CompletedIntegratorStep", 1, B(S_CONT), -1 },
    { "fmi2SetTime", 1, B(S_EVENT) | B(S_CONT), -1 },
    { "fmi2SetContinuousStates", 1, B(S_CONT), -1 },
    { "fmi2GetDerivatives", 1, B(S_EVENT) | B(S_CONT) | B(S_TERM) | B(S_ERROR), -1 },
    { "fmi2GetEventIndicators", 1, B(S_INIT) | B(S_EVENT) | B(S_CONT) | B(S_TERM) | B(S_ERROR), -1 },
    { "fmi2GetContinuousStates", 1, B(S_INIT) | B(S_EVENT) | B(S_CONT) | B(S_TERM) | B(S_ERROR), -1 },
    { "fmi2GetNominalsOfContinuousStates", 1, B(S_INST) | B(S_EVENT) | B(S_CONT) | B(S_TERM) | B(S_ERROR), -1 },
    { "fmi2DoStep", 2, B(S_STEP), -1 },
    { "fmi2GetRealStatus", 2, B(S_STEP) | B(S_TERM), -1 },
    { "fmi2GetBooleanStatus", 2, B(S_STEP) | B(S_TERM), -1 },
    { "fmi2CancelStep", 2, 0u, -1 },
};
#define N_CALLS (sizeof(calls) / sizeof(calls[0]))

static unsigned long long rng;
static unsigned next_random(unsigned n)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return (unsigned)((rng >> 33) % n);
}

/* Make call k with valid arguments (time `*t` kept as the standard's time). */
static fmi2Status make_call(fmi2Component c, unsigned k, double *t)
{
    fmi2Real x[FMU_NX + 1], v[1];
    fmi2ValueReference r = 0;
    fmi2EventInfo info;
    fmi2Boolean a, b;
    fmi2Status st;
    memset(x, 0, sizeof(x));
    v[0] = 0.25;
    switch (k) {
    case 0: return fmi2SetupExperiment(c, fmi2False, 0.0, *t, fmi2False, 0.0);
    case 1: return fmi2EnterInitializationMode(c);
    case 2: return fmi2ExitInitializationMode(c);
    case 3: return fmi2Terminate(c);
    case 4:
        st = fmi2Reset(c);
        if (st == fmi2OK) *t = 0.0;
        return st;
    case 5: return fmi2GetReal(c, &r, 1, v);
    case 6: return fmi2GetInteger(c, &r, 0, NULL);
#if FMU_NU > 0
    case 7: r = FMU_VR_U; return fmi2SetReal(c, &r, 1, v);
#else
    case 7: return fmi2SetReal(c, &r, 0, v);
#endif
    case 8: return fmi2SetDebugLogging(c, fmi2False, 0, NULL);
    case 9: return fmi2EnterEventMode(c);
    case 10: return fmi2NewDiscreteStates(c, &info);
    case 11: return fmi2EnterContinuousTimeMode(c);
    case 12: return fmi2CompletedIntegratorStep(c, fmi2True, &a, &b);
    case 13: return fmi2SetTime(c, *t);
    case 14:
        st = fmi2GetContinuousStates(c, x, FMU_NX);
        (void)st;
        return fmi2SetContinuousStates(c, x, FMU_NX);
    case 15: return fmi2GetDerivatives(c, x, FMU_NX);
    case 16: return fmi2GetEventIndicators(c, x, 0);
    case 17: return fmi2GetContinuousStates(c, x, FMU_NX);
    case 18: return fmi2GetNominalsOfContinuousStates(c, x, FMU_NX);
    case 19:
        st = fmi2DoStep(c, *t, 1e-3, fmi2True);
        if (st == fmi2OK || st == fmi2Warning) *t += 1e-3;
        return st;
    case 20: return fmi2GetRealStatus(c, fmi2LastSuccessfulTime, x);
    case 21: return fmi2GetBooleanStatus(c, fmi2Terminated, &a);
    default: return fmi2CancelStep(c);
    }
}

static int random_sequences(unsigned long long seed, int count)
{
    static const char *const state_names[] = { "Instantiated", "Initialization Mode", "Event Mode",
                                               "Continuous-Time Mode", "Step Complete", "Terminated", "Error" };
    long total = 0;
    int s;
    rng = seed * 2862933555777941757ULL + 3037000493ULL;
    for (s = 0; s < count; s++) {
        const fmi2Type type = next_random(2) ? fmi2CoSimulation : fmi2ModelExchange;
        fmi2Component c = make(type);
        int state = S_INST, n = 1 + (int)next_random(40), j;
        double t = 0.0;
        for (j = 0; j < n; j++, total++) {
            const unsigned k = next_random((unsigned)N_CALLS);
            const struct call *f = &calls[k];
            const int wrong_interface = (f->only == 1 && type != fmi2ModelExchange) || (f->only == 2 && type != fmi2CoSimulation);
            const int allowed = !wrong_interface && (f->allowed & B(state)) != 0u;
            fmi2Status st;
            forget();
            st = make_call(c, k, &t);
            if (allowed && st == fmi2Error) {
                printf("FAIL sequence %d (seed %llu), call %d: %s in %s refused: %s\n", s, seed, j, f->name, state_names[state], last_message);
                return 1;
            }
            if (!allowed && (st != fmi2Error || messages == 0 || last_status != fmi2Error)) {
                printf("FAIL sequence %d (seed %llu), call %d: %s %s in %s gave status %d%s\n", s, seed, j, f->name,
                       wrong_interface ? "(the other interface)" : "", state_names[state], (int)st,
                       messages == 0 ? " and logged nothing" : "");
                return 1;
            }
            if (allowed) {
                if (f->next == -2) state = type == fmi2ModelExchange ? S_EVENT : S_STEP;
                else if (f->next >= 0) state = f->next;
            }
        }
        fmi2FreeInstance(c);
    }
    printf("ok %ld calls\n", total);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 2 && strcmp(argv[1], "misuse") == 0) {
        misuse();
        return failures == 0 ? 0 : 1;
    }
    if (argc == 4 && strcmp(argv[1], "random") == 0) {
        return random_sequences(strtoull(argv[2], NULL, 10), atoi(argv[3]));
    }
    fprintf(stderr, "usage: fmu_calls misuse | random SEED COUNT\n");
    return 2;
}
