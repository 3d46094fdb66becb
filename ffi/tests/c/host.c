/* The host C program of shm-ffi: runs the firmware configurations' episodes through the C
 * interface and prints the trace lines the Rust host run prints (fw-example's trace.rs, without
 * instruction counts): INIT, STEP and EPISODE per episode, then the RESTART check.
 *
 *   host <ext78|vent|cuprite> [episodes] [cuprite model blob]
 *
 * Built against shm-ffi's static library it runs ext78 and cuprite; with -DSHM_VENT_ONLY against
 * the vent crate's (ffi/vent: its header, no model blob), the way a user's own crate is used.
 * One program links one Rust static library: two would define the same Rust symbols twice.
 *
 * Built and compared line by line with the Rust trace by ffi/tests/c_host.rs and
 * ffi/vent/tests/c_host.rs. Compile with
 * -ffp-contract=off: the returns are summed in float exactly as the Rust loop sums them. */
#include <inttypes.h> /* PRIu32, PRIx32 (newlib 3.3 lacks PRIu64 under -std=c11: ep prints as %llu) */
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
    shm_status (*save)(void *, uint8_t *, size_t, size_t *);
    shm_status (*load)(void *, const uint8_t *, size_t);
    shm_status (*belief_digest)(void *, uint32_t *);
    shm_status (*steps)(void *, uint32_t *);
    shm_status (*discount)(void *, float *);
    shm_status (*world_start)(void *, uint64_t);
    shm_status (*world_step)(void *, uint8_t, float *, size_t, size_t *, float *, uint8_t *);
    shm_status (*world_terminal)(void *, uint8_t *);
} agent_api;

#define AGENT_API(x, init)                                                                  \
    {                                                                                        \
        #x, shm_##x##_block_size, shm_##x##_block_align, shm_##x##_observation_len,          \
            shm_##x##_checkpoint_capacity, shm_##x##_max_steps, shm_##x##_run_seed,          \
            init, shm_##x##_decide, shm_##x##_last_decision, shm_##x##_observe,    \
            shm_##x##_save, shm_##x##_load, shm_##x##_belief_digest, shm_##x##_steps,        \
            shm_##x##_discount, shm_##x##_world_start, shm_##x##_world_step,                 \
            shm_##x##_world_terminal                                                         \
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
        printf(" digest=0x%08" PRIx32 " sims=%" PRIu32 " nodes=%" PRIu32 " edges=%" PRIu32
               " parts=%" PRIu32 " depth=%" PRIu32 " full=%" PRIu32,
               s.digest, s.d.simulations, s.d.nodes, s.d.edges, s.d.particles, s.d.max_depth,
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
    crc32 c;
    crc_init(&c);
    crc_push(&c, buf, n - 4); /* the frame without its CRC trailer */
    printf("RESTART cfg=%s ep=%d at=%" PRIu32 " bytes=%lu checkpoint_crc=0x%08" PRIx32
           " remaining=%" PRIu32 "/%" PRIu32 " trajectory_crc=0x%08" PRIx32 "/0x%08" PRIx32
           " identical=%d\n",
           api->name, RESTART_EPISODE, at, (unsigned long)n, crc_finish(&c), steps[0], steps[1], crc[0], crc[1],
           steps[0] == steps[1] && crc[0] == crc[1]);
}

static const agent_api *find_agent(const char *name) {
    for (size_t i = 0; i < sizeof AGENTS / sizeof AGENTS[0]; i++)
        if (strcmp(name, AGENTS[i].name) == 0) return &AGENTS[i];
    return NULL;
}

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
int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s <ext78|vent|cuprite> [episodes] [cuprite model blob]\n",
                argv[0]);
        return 2;
    }
    const agent_api *api = find_agent(argv[1]);
    if (!api) {
        fprintf(stderr, "unknown agent %s\n", argv[1]);
        return 2;
    }
    uint64_t episodes = argc > 2 ? strtoull(argv[2], NULL, 10) : 20;
    uint8_t *blob_bytes = NULL;
#ifndef SHM_VENT_ONLY
    const char *blob = argc > 3 ? argv[3] : "data/cuprite/model.bin";
    if (api->init == cuprite_init && !read_file(blob, &blob_bytes, &cuprite_blob_len)) {
        fprintf(stderr, "cannot read the model blob %s\n", blob);
        return 1;
    }
    cuprite_blob = blob_bytes;
#endif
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
