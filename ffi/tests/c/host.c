/* The host C program of shm-ffi: runs the firmware configurations' episodes through the C
 * interface and prints the trace lines the Rust host run prints (fw-example's trace.rs, without
 * instruction counts): INIT, STEP and EPISODE per episode, then the RESTART check.
 *
 *   host <ext78|vent|cuprite> [episodes] [cuprite model blob]
 *   host refusals <agent> [cuprite model blob]
 *        observations refused for each reason, and what shm_<agent>_last_observation_error
 *        says about each (REFUSED lines; ffi/tests/c_host.rs and ffi/vent/tests/c_host.rs)
 *   host other-configuration <saver> <loader> [cuprite model blob]
 *        a checkpoint and mission slots of <saver> given to <loader> (OTHER lines)
 *
 * Built against shm-ffi's static library it runs ext78 and cuprite; with -DSHM_VENT_ONLY against
 * the vent crate's (ffi/vent: its header, no model blob), the way a user's own crate is used.
 * One program links one Rust static library: two would define the same Rust symbols twice.
 *
 * Built and compared line by line with the Rust trace by ffi/tests/c_host.rs and
 * ffi/vent/tests/c_host.rs. Compile with
 * -ffp-contract=off: the returns are summed in float exactly as the Rust loop sums them. */
#include <inttypes.h> /* PRIu32, PRIx32 (newlib 3.3 lacks PRIu64 under -std=c11: ep prints as %llu) */
#include <math.h>     /* NAN */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef SHM_VENT_ONLY
#include "shm_ffi_vent.h"
#else
#include "shm_ffi.h"
#endif

/* One agent's functions (the C interface names every agent's functions alike). */
typedef struct agent_api {
    const char *name;
    size_t (*block_size)(void);
    size_t (*block_align)(void);
    size_t (*observation_len)(void);
    size_t (*checkpoint_capacity)(void);
    uint32_t (*max_steps)(void);
    uint64_t (*run_seed)(void);
    shm_status (*init)(void *, size_t, uint64_t);
    shm_status (*decide)(void *, uint8_t *);
    shm_status (*last_decision)(void *, shm_decision *);
    shm_status (*observe)(void *, uint8_t, const float *, size_t, uint8_t *);
    shm_status (*last_observation_error)(const void *, shm_observation_error *);
    shm_status (*save)(void *, uint8_t *, size_t, size_t *);
    shm_status (*load)(void *, const uint8_t *, size_t);
    shm_status (*belief_digest)(void *, uint32_t *);
    shm_status (*hypotheses)(void *, shm_hypotheses *);
    shm_status (*steps)(void *, uint32_t *);
    shm_status (*discount)(void *, float *);
    shm_status (*world_start)(void *, uint64_t);
    shm_status (*world_step)(void *, uint8_t, float *, size_t, size_t *, float *, uint8_t *);
    shm_status (*world_terminal)(void *, uint8_t *);
    size_t (*slot_bytes)(void);
    shm_status (*mission_run)(void *, uint32_t, uint64_t, const shm_platform *,
                              const shm_storage *, shm_on_event_fn, void *, shm_summary *);
    shm_status (*mission_boot)(const shm_storage *, int32_t, shm_found *);
    shm_status (*mission_resume)(void *, const shm_platform *, const shm_storage *,
                                 shm_on_event_fn, void *, uint32_t *, shm_summary *);
} agent_api;

#define AGENT_API(x, init)                                                                  \
    {                                                                                        \
        #x, shm_##x##_block_size, shm_##x##_block_align, shm_##x##_observation_len,          \
            shm_##x##_checkpoint_capacity, shm_##x##_max_steps, shm_##x##_run_seed,          \
            init, shm_##x##_decide, shm_##x##_last_decision, shm_##x##_observe,              \
            shm_##x##_last_observation_error, shm_##x##_save, shm_##x##_load,                \
            shm_##x##_belief_digest, shm_##x##_hypotheses, shm_##x##_steps,                  \
            shm_##x##_discount,                                                              \
            shm_##x##_world_start, shm_##x##_world_step, shm_##x##_world_terminal,           \
            shm_##x##_slot_bytes, shm_##x##_mission_run, shm_##x##_mission_boot,             \
            shm_##x##_mission_resume                                                         \
    }

#ifndef SHM_VENT_ONLY
/* Cuprite's scenario comes from its model blob, which the host program reads from a file
 * (argument 3, default data/cuprite/model.bin) and the firmware has linked into its image
 * (objcopy -I binary), and which init copies into the block. */
static const uint8_t *cuprite_blob;
static size_t cuprite_blob_len;
static shm_status cuprite_init(void *block, size_t len, uint64_t seed) {
    return shm_cuprite_init(block, len, seed, cuprite_blob, cuprite_blob_len);
}
#endif
#if !defined(SHM_FIRMWARE) && !defined(SHM_VENT_ONLY)
static int read_file(const char *path, uint8_t **out, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    size_t cap = 1 << 16, n = 0;
    uint8_t *b = malloc(cap);
    for (size_t r; b && (r = fread(b + n, 1, cap - n, f)) > 0;) {
        n += r;
        if (n == cap) b = realloc(b, cap *= 2);
    }
    fclose(f);
    *out = b;
    *len = n;
    return b != NULL;
}
#endif

static const agent_api AGENTS[] = {
#ifdef SHM_VENT_ONLY
    AGENT_API(vent, shm_vent_init),
#else
    AGENT_API(ext78, shm_ext78_init),
    AGENT_API(cuprite, cuprite_init),
#endif
};

/* The episode and step of the checkpoint-and-restart check (fw-example's mission.rs). */
#define RESTART_EPISODE 0
#define RESTART_AT 10
/* The largest observation any exported agent returns. */
#define MAX_OBS 64

static void check(shm_status s, const char *what) {
    if (s != SHM_STATUS_OK) {
        fprintf(stderr, "%s: %s (%d)\n", what, shm_status_message(s), (int)s);
        exit(1);
    }
}

/* Line::milli: round-half-away of v * 1000 in float arithmetic. */
static long long milli(float v) {
    float x = v * 1000.0f;
    float r = x >= 0.0f ? x + 0.5f : x - 0.5f;
    return (long long)r;
}

static void print_milli(float v) {
    if (v != v) {
        fputs("nan", stdout);
    } else {
        printf("%lld", milli(v));
    }
}

static uint32_t float_bits(float f) {
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

/* CRC-32 (IEEE 802.3, reflected 0xEDB88320), streaming, as shm_core::codec::Crc32. */
typedef struct crc32 {
    uint32_t v;
} crc32;
static void crc_init(crc32 *c) { c->v = 0xFFFFFFFFu; }
static void crc_push(crc32 *c, const uint8_t *p, size_t n) {
    for (size_t i = 0; i < n; i++) {
        c->v ^= p[i];
        for (int k = 0; k < 8; k++) c->v = (c->v >> 1) ^ (0xEDB88320u & (0u - (c->v & 1u)));
    }
}
static void crc_u32(crc32 *c, uint32_t x) {
    uint8_t b[4] = {(uint8_t)x, (uint8_t)(x >> 8), (uint8_t)(x >> 16), (uint8_t)(x >> 24)};
    crc_push(c, b, 4);
}
static uint32_t crc_finish(const crc32 *c) { return c->v ^ 0xFFFFFFFFu; }

static const char *fallback_name(shm_fallback f) {
    switch (f) {
    case SHM_FALLBACK_NO_SIMULATION: return "no_simulation";
    case SHM_FALLBACK_CONFIG: return "config";
    case SHM_FALLBACK_EMPTY_BELIEF: return "empty_belief";
    case SHM_FALLBACK_BAD_PROBLEM: return "bad_problem";
    case SHM_FALLBACK_NO_ROOM: return "no_room";
    case SHM_FALLBACK_ILLEGAL_ACTION: return "illegal_action";
    default: return NULL;
    }
}

/* An episode in progress: what the Rust mission's Runner holds besides the agent. */
typedef struct episode {
    uint32_t t;
    float disc, ret, total;
    uint32_t deprivations, plan_failures;
} episode;

/* One step record, for the STEP line and the trajectory CRC. */
typedef struct step {
    uint8_t action;
    float reward;
    uint32_t digest;
    shm_hypotheses h;
    shm_decision d;
    uint8_t deprived;
} step;

/* The mission loop's step: plan, act in the world, observe. Returns 0 when the episode is over
 * (the step limit or a terminal true state). */
static int run_step(const agent_api *api, void *block, episode *e, float gamma, step *out) {
    uint8_t terminal = 0;
    check(api->world_terminal(block, &terminal), "world_terminal");
    if (e->t >= api->max_steps() || terminal) return 0;
    uint8_t action = 0;
    check(api->decide(block, &action), "decide");
    check(api->last_decision(block, &out->d), "last_decision");
    float obs[MAX_OBS];
    size_t obs_len = 0;
    float reward = 0.0f;
    check(api->world_step(block, action, obs, MAX_OBS, &obs_len, &reward, &terminal),
          "world_step");
    uint8_t deprived = 0;
    if (api->observe(block, action, obs, obs_len, &deprived) != SHM_STATUS_OK) deprived = 1;
    e->ret += e->disc * reward;
    e->total += reward;
    e->disc *= gamma;
    e->t += 1;
    e->deprivations += deprived;
    e->plan_failures += out->d.fallback != SHM_FALLBACK_NONE;
    out->action = action;
    out->reward = reward;
    out->deprived = deprived;
    check(api->belief_digest(block, &out->digest), "belief_digest");
    check(api->hypotheses(block, &out->h), "hypotheses");
    return 1;
}

/* init + world_start with the seeds of episode `ep`. */
static void start(const agent_api *api, void *block, uint64_t ep, episode *e, float *gamma) {
    uint64_t ws = 0, as = 0;
    check(shm_episode_seeds(api->run_seed(), ep, &ws, &as), "episode_seeds");
    check(api->init(block, api->block_size(), as), "init");
    check(api->world_start(block, ws), "world_start");
    check(api->discount(block, gamma), "discount");
    memset(e, 0, sizeof *e);
    e->disc = 1.0f;
}

static void run_episode(const agent_api *api, void *block, uint64_t ep) {
    episode e;
    float gamma;
    start(api, block, ep, &e, &gamma);
    uint32_t digest = 0;
    check(api->belief_digest(block, &digest), "belief_digest");
    printf("INIT cfg=%s ep=%llu digest=0x%08" PRIx32 "\n", api->name, (unsigned long long)ep, digest);
    step s;
    while (run_step(api, block, &e, gamma, &s)) {
        printf("STEP cfg=%s ep=%llu t=%" PRIu32 " a=%u r=", api->name, (unsigned long long)ep, e.t - 1,
               (unsigned)s.action);
        print_milli(s.reward);
        printf(" digest=0x%08" PRIx32, s.digest);
        /* P(h | data) of an agent with hypotheses (Cuprite), as the firmware trace prints it. */
        for (uint8_t h = 0; h < s.h.count && h < SHM_MAX_HYPOTHESES; h++) {
            fputs(h == 0 ? " ph=" : ",", stdout);
            print_milli(s.h.p[h]);
        }
        printf(" sims=%" PRIu32 " nodes=%" PRIu32 " edges=%" PRIu32
               " parts=%" PRIu32 " depth=%" PRIu32 " full=%" PRIu32,
               s.d.simulations, s.d.nodes, s.d.edges, s.d.particles, s.d.max_depth,
               s.d.arena_full);
        const char *fb = fallback_name(s.d.fallback);
        if (fb) printf(" fallback=%s", fb);
        if (s.deprived) fputs(" deprived", stdout);
        putchar('\n');
    }
    uint8_t terminal = 0;
    check(api->world_terminal(block, &terminal), "world_terminal");
    printf("EPISODE cfg=%s ep=%llu steps=%" PRIu32 " ret=", api->name, (unsigned long long)ep, e.t);
    print_milli(e.ret);
    printf(" ret_bits=0x%08" PRIx32 " total=", float_bits(e.ret));
    print_milli(e.total);
    printf(" terminated=%u deprived=%" PRIu32 " plan_failed=%" PRIu32 "\n", (unsigned)terminal,
           e.deprivations, e.plan_failures);
}

/* The rest of the episode: steps run and the CRC over (action, reward bits, digest). */
static void continuation(const agent_api *api, void *block, episode *e, float gamma,
                         uint32_t *steps, uint32_t *crc_out) {
    crc32 c;
    crc_init(&c);
    step s;
    *steps = 0;
    while (run_step(api, block, e, gamma, &s)) {
        crc_push(&c, &s.action, 1);
        crc_u32(&c, float_bits(s.reward));
        crc_u32(&c, s.digest);
        *steps += 1;
    }
    *crc_out = crc_finish(&c);
}

/* Checkpoint after RESTART_AT steps, run on, load the checkpoint ("reset"), run on again. */
static void restart_check(const agent_api *api, void *block, uint8_t *buf, size_t cap) {
    episode e;
    float gamma;
    start(api, block, RESTART_EPISODE, &e, &gamma);
    step s;
    while (e.t < RESTART_AT && run_step(api, block, &e, gamma, &s)) {
    }
    size_t n = 0;
    check(api->save(block, buf, cap, &n), "save");
    episode saved = e;
    uint32_t at = e.t, steps[2], crc[2];
    continuation(api, block, &e, gamma, &steps[0], &crc[0]);
    check(api->load(block, buf, n), "load");
    e = saved;
    check(api->steps(block, &e.t), "steps");
    continuation(api, block, &e, gamma, &steps[1], &crc[1]);
    /* The checkpoint is the C interface's configuration header, then the core's frame: the
     * frame is what the Rust trace's RESTART line describes (its length, its CRC). */
    const uint8_t *frame = buf + SHM_CHECKPOINT_HEADER_BYTES;
    size_t frame_len = n - SHM_CHECKPOINT_HEADER_BYTES;
    crc32 c;
    crc_init(&c);
    crc_push(&c, frame, frame_len - 4); /* the frame without its CRC trailer */
    printf("RESTART cfg=%s ep=%d at=%" PRIu32 " bytes=%lu checkpoint_crc=0x%08" PRIx32
           " remaining=%" PRIu32 "/%" PRIu32 " trajectory_crc=0x%08" PRIx32 "/0x%08" PRIx32
           " identical=%d\n",
           api->name, RESTART_EPISODE, at, (unsigned long)frame_len, crc_finish(&c), steps[0], steps[1], crc[0], crc[1],
           steps[0] == steps[1] && crc[0] == crc[1]);
}

static const agent_api *find_agent(const char *name) {
    for (size_t i = 0; i < sizeof AGENTS / sizeof AGENTS[0]; i++)
        if (strcmp(name, AGENTS[i].name) == 0) return &AGENTS[i];
    return NULL;
}

#ifndef SHM_FIRMWARE
/* ---- refusals: what the C caller is told about a refused call ---------------------------- */

/* A cleared block of the agent's size and alignment (the block contract). */
static void *new_block(const agent_api *api) {
    size_t a = api->block_align(), n = (api->block_size() + a - 1) / a * a;
    void *b = aligned_alloc(a, n);
    if (!b) exit(1);
    memset(b, 0, n);
    return b;
}

static const char *observation_error_name(shm_observation_error e) {
    switch (e) {
    case SHM_OBSERVATION_ERROR_NONE: return "none";
    case SHM_OBSERVATION_ERROR_NON_FINITE: return "non_finite";
    case SHM_OBSERVATION_ERROR_OUT_OF_RANGE: return "out_of_range";
    case SHM_OBSERVATION_ERROR_SUBNORMAL: return "subnormal";
    case SHM_OBSERVATION_ERROR_WRONG_LENGTH: return "wrong_length";
    case SHM_OBSERVATION_ERROR_NO_SUCH_ACTION: return "no_such_action";
    case SHM_OBSERVATION_ERROR_UNEXPECTED_OBSERVATION: return "unexpected_observation";
    }
    return "unknown";
}

/* One observe of `obs[0..len]` as the observation of `action`, its status and what
 * last_observation_error says about it, as a REFUSED line. Returns the status. */
static shm_status observe_case(const agent_api *api, void *block, const char *what,
                               uint8_t action, const float *obs, size_t len) {
    uint8_t deprived = 0;
    shm_status s = api->observe(block, action, obs, len, &deprived);
    shm_observation_error why = SHM_OBSERVATION_ERROR_NONE;
    check(api->last_observation_error(block, &why), "last_observation_error");
    printf("REFUSED cfg=%s case=%s status=%d detail=%s\n", api->name, what, (int)s,
           observation_error_name(why));
    return s;
}

/* Episode 0 up to its first sensing action (found through the interface: a sensing action
 * observed with no observation is refused as a wrong length; any other is a move, executed in
 * the world and observed), then every kind of bad observation of it, then the real one. */
static int refusals(const agent_api *api) {
    void *block = new_block(api);
    episode e;
    float gamma;
    start(api, block, 0, &e, &gamma);
    uint8_t decided = 0, a = 0, terminal = 0;
    float obs[MAX_OBS + 1], reward = 0.0f;
    size_t n = 0;
    check(api->decide(block, &decided), "decide");
    for (;; a++) {
        shm_status s = api->observe(block, a, NULL, 0, NULL);
        if (s == SHM_STATUS_BAD_OBSERVATION) break;
        check(s, "observe a move");
        check(api->world_step(block, a, obs, MAX_OBS, &n, &reward, &terminal), "world_step");
        check(api->decide(block, &decided), "decide");
        if (a == 255) return 1;
    }
    observe_case(api, block, "none", a, NULL, 0);
    check(api->world_step(block, a, obs, MAX_OBS, &n, &reward, &terminal), "world_step");
    if (n == 0 || n != api->observation_len()) return 1;
    float bad[MAX_OBS + 1];
    memcpy(bad, obs, sizeof bad);
    bad[0] = NAN;
    observe_case(api, block, "nan", a, bad, n);
    bad[0] = 1e30f;
    observe_case(api, block, "huge", a, bad, n);
    bad[0] = 1e-40f; /* subnormal */
    observe_case(api, block, "subnormal", a, bad, n);
    observe_case(api, block, "short", a, obs, n - 1);
    obs[n] = obs[0];
    observe_case(api, block, "long", a, obs, n + 1);
    observe_case(api, block, "no_such_action", 255, obs, n);
    if (a > 0) observe_case(api, block, "move_with_observation", 0, obs, n);
    observe_case(api, block, "valid", a, obs, n);
    observe_case(api, block, "again", a, obs, n);
    /* The accessor refuses what every function refuses. */
    shm_observation_error why = SHM_OBSERVATION_ERROR_NONE;
    printf("ACCESSOR cfg=%s block=null status=%d\n", api->name,
           (int)api->last_observation_error(NULL, &why));
    printf("ACCESSOR cfg=%s block=misaligned status=%d\n", api->name,
           (int)api->last_observation_error((const uint8_t *)block + 1, &why));
    printf("ACCESSOR cfg=%s out=null status=%d\n", api->name,
           (int)api->last_observation_error(block, NULL));
    void *cleared = new_block(api);
    printf("ACCESSOR cfg=%s block=cleared status=%d\n", api->name,
           (int)api->last_observation_error(cleared, &why));
    free(cleared);
    free(block);
    return 0;
}

#ifndef SHM_VENT_ONLY
/* ---- another configuration's checkpoint and mission slots -------------------------------- */

/* The platform of the mission: the agent's simulated world in a block of its own. */
typedef struct rover {
    const agent_api *api;
    void *world;
    uint32_t executed, fail_at;
} rover;

static int32_t rover_execute(void *ctx, uint8_t action, float *obs, size_t obs_cap,
                             shm_executed *out) {
    rover *r = ctx;
    if (r->executed == r->fail_at) return -1;
    size_t n = 0;
    float reward = 0.0f;
    uint8_t terminal = 0;
    if (r->api->world_step(r->world, action, obs, obs_cap, &n, &reward, &terminal) !=
        SHM_STATUS_OK)
        return -2;
    r->executed += 1;
    out->obs_len = n;
    out->reward = reward;
    out->go_on = !terminal;
    return 0;
}

static uint8_t rover_safe_action(void *ctx) {
    (void)ctx;
    return 0;
}

/* `saver`'s checkpoint (after 2 steps) loaded by `loader`, and `saver`'s mission slots (2 steps
 * committed, then the platform fails) booted and resumed by `loader`: OTHER lines. */
static int other_configuration(const agent_api *saver, const agent_api *loader) {
    void *sb = new_block(saver), *lb = new_block(loader);
    episode e;
    float gamma;
    step st;
    start(saver, sb, 0, &e, &gamma);
    for (int i = 0; i < 2; i++) run_step(saver, sb, &e, gamma, &st);
    size_t cap = saver->checkpoint_capacity(), n = 0;
    uint8_t *buf = malloc(cap);
    if (!buf) return 1;
    check(saver->save(sb, buf, cap, &n), "save");
    start(loader, lb, 0, &e, &gamma);
    uint32_t before = 0, after = 0;
    check(loader->belief_digest(lb, &before), "belief_digest");
    shm_status s = loader->load(lb, buf, n);
    check(loader->belief_digest(lb, &after), "belief_digest");
    printf("OTHER cfg=%s from=%s call=load status=%d unchanged=%d\n", loader->name, saver->name,
           (int)s, before == after);
    printf("OTHER cfg=%s from=%s call=load status=%d\n", saver->name, saver->name,
           (int)saver->load(sb, buf, n));
    /* The mission: memory-mapped slots large enough for either agent. */
    size_t slot = saver->slot_bytes() > loader->slot_bytes() ? saver->slot_bytes()
                                                             : loader->slot_bytes();
    shm_storage storage;
    memset(&storage, 0, sizeof storage);
    storage.mapped = calloc(2, slot);
    storage.mapped_len = 2 * slot;
    storage.granule = 1;
    void *world = new_block(saver);
    uint64_t ws = 0, as = 0;
    check(shm_episode_seeds(saver->run_seed(), 0, &ws, &as), "episode_seeds");
    check(saver->init(sb, saver->block_size(), as), "init");
    check(saver->init(world, saver->block_size(), 0), "init world");
    check(saver->world_start(world, ws), "world_start");
    rover r = {saver, world, 0, 2};
    shm_platform platform = {&r, rover_execute, rover_safe_action, NULL, NULL};
    s = saver->mission_run(sb, 0, as, &platform, &storage, NULL, NULL, NULL);
    if (s != SHM_STATUS_PLATFORM_FAILED || !storage.mapped) return 1;
    shm_found found;
    memset(&found, 0, sizeof found);
    printf("OTHER cfg=%s from=%s call=mission_boot status=%d\n", loader->name, saver->name,
           (int)loader->mission_boot(&storage, SHM_RESET_CAUSE_WATCHDOG, &found));
    r.fail_at = UINT32_MAX;
    uint32_t ep = 0;
    printf("OTHER cfg=%s from=%s call=mission_resume status=%d\n", loader->name, saver->name,
           (int)loader->mission_resume(lb, &platform, &storage, NULL, NULL, &ep, NULL));
    s = saver->mission_boot(&storage, SHM_RESET_CAUSE_WATCHDOG, &found);
    printf("OTHER cfg=%s from=%s call=mission_boot status=%d t=%u\n", saver->name, saver->name,
           (int)s, (unsigned)found.t);
    free(storage.mapped);
    free(world);
    free(buf);
    free(lb);
    free(sb);
    return 0;
}
#endif
#endif

#ifdef SHM_FIRMWARE
/* The C firmware (Cortex-M4F and RISC-V under QEMU, see tests/c/m4f/ and tests/c/rv32/): the
 * same program with the block and the checkpoint buffer as statics, the agent and the episode
 * count fixed at build time (-DSHM_FIRMWARE=\"ext78\" -DSHM_EPISODES=20), output through
 * semihosting. */
#ifndef SHM_EPISODES
#define SHM_EPISODES 20
#endif
#define FW_BLOCK_BYTES (160u * 1024u)
#define FW_CHECKPOINT_BYTES (17u * 1024u)
static _Alignas(8) uint8_t fw_block[FW_BLOCK_BYTES];
static uint8_t fw_checkpoint[FW_CHECKPOINT_BYTES];
/* Opens the semihosting standard streams (newlib's librdimon; rv32/semihost.c on picolibc). */
extern void initialise_monitor_handles(void);
#ifndef SHM_VENT_ONLY
/* data/cuprite/model.bin, linked in by `objcopy -I binary` (see m4f/run.sh). */
extern const uint8_t _binary_model_bin_start[], _binary_model_bin_end[];
#endif

int main(void) {
    initialise_monitor_handles();
#ifndef SHM_VENT_ONLY
    cuprite_blob = _binary_model_bin_start;
    cuprite_blob_len = (size_t)(_binary_model_bin_end - _binary_model_bin_start);
#endif
    const agent_api *api = find_agent(SHM_FIRMWARE);
    if (!api || api->block_size() > sizeof fw_block || api->block_align() > 8 ||
        api->checkpoint_capacity() > sizeof fw_checkpoint) {
        fprintf(stderr, "agent %s does not fit the static block\n", SHM_FIRMWARE);
        return 1;
    }
    for (uint64_t ep = 0; ep < SHM_EPISODES; ep++) run_episode(api, fw_block, ep);
    restart_check(api, fw_block, fw_checkpoint, sizeof fw_checkpoint);
    fflush(stdout);
    return 0;
}
#else
/* Reads the cuprite model blob for `api` (if it is cuprite) from `path`; 0 if it cannot. */
static int blob_for(const agent_api *api, const char *path, uint8_t **bytes) {
#ifndef SHM_VENT_ONLY
    if (api->init == cuprite_init) {
        if (!*bytes && !read_file(path, bytes, &cuprite_blob_len)) {
            fprintf(stderr, "cannot read the model blob %s\n", path);
            return 0;
        }
        cuprite_blob = *bytes;
    }
#else
    (void)api;
    (void)path;
    (void)bytes;
#endif
    return 1;
}

static const agent_api *agent_named(const char *name) {
    const agent_api *api = find_agent(name);
    if (!api) {
        fprintf(stderr, "unknown agent %s\n", name);
        exit(2);
    }
    return api;
}

int main(int argc, char **argv) {
    uint8_t *blob_bytes = NULL;
    if (argc >= 3 && strcmp(argv[1], "refusals") == 0) {
        const agent_api *api = agent_named(argv[2]);
        if (!blob_for(api, argc > 3 ? argv[3] : "data/cuprite/model.bin", &blob_bytes)) return 1;
        int rc = refusals(api);
        free(blob_bytes);
        return rc;
    }
#ifndef SHM_VENT_ONLY
    if (argc >= 4 && strcmp(argv[1], "other-configuration") == 0) {
        const agent_api *saver = agent_named(argv[2]), *loader = agent_named(argv[3]);
        const char *blob = argc > 4 ? argv[4] : "data/cuprite/model.bin";
        if (!blob_for(saver, blob, &blob_bytes) || !blob_for(loader, blob, &blob_bytes)) return 1;
        int rc = other_configuration(saver, loader);
        free(blob_bytes);
        return rc;
    }
#endif
    if (argc < 2) {
        fprintf(stderr, "usage: %s <ext78|vent|cuprite> [episodes] [cuprite model blob]\n",
                argv[0]);
        return 2;
    }
    const agent_api *api = agent_named(argv[1]);
    uint64_t episodes = argc > 2 ? strtoull(argv[2], NULL, 10) : 20;
    if (!blob_for(api, argc > 3 ? argv[3] : "data/cuprite/model.bin", &blob_bytes)) return 1;
    /* The caller owns the memory: one block, aligned as the agent asks, and a checkpoint
     * buffer. (On a flight computer both would be statics or a partition.) */
    void *block = aligned_alloc(api->block_align(),
                                (api->block_size() + api->block_align() - 1) /
                                    api->block_align() * api->block_align());
    size_t cap = api->checkpoint_capacity();
    uint8_t *buf = malloc(cap);
    if (!block || !buf) return 1;
    memset(block, 0, api->block_size()); /* the contract: the first 8 bytes initialised */
    for (uint64_t ep = 0; ep < episodes; ep++) run_episode(api, block, ep);
    restart_check(api, block, buf, cap);
    free(buf);
    free(block);
    free(blob_bytes);
    return 0;
}
#endif
