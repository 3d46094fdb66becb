/* The vent example's mission in C with the flight runtime: the C program is the platform
 * (callbacks that execute actions) and owns the checkpoint storage; shm_vent_mission_run
 * decides, checkpoints after every step and commits; shm_vent_mission_boot and
 * shm_vent_mission_resume go on after a reset. It prints the trace lines of the Rust host run
 * (INIT, STEP, EPISODE), so ffi/vent/tests/c_mission.rs compares them with
 * fw-example/golden/vent.txt.
 *
 *   mission run <ram|eeprom> [episodes]       episodes 0.. with checkpoints in that storage
 *   mission resume <ram|eeprom> <at>          episode 0, its platform failing at step <at>
 *                                             (as a reset would stop it), then boot + resume
 *
 * The vehicle here is the scenario's simulated world in a second block (shm_vent_world_*): a
 * stand-in for a rover, which the test build has (feature sim-world). The agent's block is
 * never touched by a callback during a mission (the contract: one call at a time per block).
 * Storage:
 *   ram     memory-mapped: the two halves of one buffer (what .noinit RAM or FRAM would be);
 *   eeprom  through driver callbacks: two slots on a simulated page-programmed device with a
 *           16-byte program unit, which refuses unaligned writes and reads beyond its end.
 * With -DSHM_FIRMWARE (ffi/tests/c/m4f/run.sh, ffi/tests/c/rv32/run.sh) the program takes no
 * arguments: it runs `run ram 20` and then `resume eeprom 10`, its memory from a static arena,
 * its output through semihosting.
 * Compile with -ffp-contract=off (the returns are summed in float as the Rust loop sums them). */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "shm_ffi_vent.h"

#define GRANULE 16u

#ifdef SHM_FIRMWARE
/* The firmware's memory: two blocks, the slots, the device and the scratch buffer fit. */
#define ARENA_BYTES (128u * 1024u)
static _Alignas(8) uint8_t arena[ARENA_BYTES];
static size_t arena_used;
/* `n` zeroed bytes aligned to `align` (a power of two) from the arena; NULL when it is full. */
static void *mem(size_t n, size_t align) {
    size_t at = (arena_used + align - 1) & ~(align - 1);
    if (at > ARENA_BYTES || n > ARENA_BYTES - at) return NULL;
    arena_used = at + n;
    return arena + at;
}
static void release(void *p) { (void)p; }
/* Frees the whole arena (between the two runs of the firmware's main). */
static void arena_reset(void) { arena_used = 0; }
#else
static void *mem(size_t n, size_t align) {
    void *p = aligned_alloc(align, (n + align - 1) / align * align);
    if (p) memset(p, 0, n);
    return p;
}
static void release(void *p) { free(p); }
#endif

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

static uint32_t float_bits(float f) {
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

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

/* ---- the platform: the simulated world in its own block ---------------------------------- */

typedef struct vehicle {
    void *world;        /* a vent block whose world runs the true state */
    uint32_t executed;  /* steps executed in this episode */
    uint32_t fail_at;   /* execute fails at this step (UINT32_MAX: never) */
    uint32_t kicks;     /* watchdog kicks seen */
} vehicle;

static int32_t vehicle_execute(void *ctx, uint8_t action, float *obs, size_t obs_cap,
                               shm_executed *out) {
    vehicle *v = ctx;
    if (v->executed == v->fail_at) return -1; /* the "reset": nothing executed */
    size_t n = 0;
    float reward = 0.0f;
    uint8_t terminal = 0;
    if (shm_vent_world_step(v->world, action, obs, obs_cap, &n, &reward, &terminal) !=
        SHM_STATUS_OK)
        return -2;
    v->executed += 1;
    out->obs_len = n;
    out->reward = reward;
    out->go_on = !terminal;
    return 0;
}

static uint8_t vehicle_safe_action(void *ctx) {
    (void)ctx;
    return 0;
}

static void vehicle_kick(void *ctx) { ((vehicle *)ctx)->kicks += 1; }

static shm_platform platform_of(vehicle *v) {
    shm_platform p = {v, vehicle_execute, vehicle_safe_action, vehicle_kick, NULL};
    return p;
}

/* ---- storage ---------------------------------------------------------------------------- */

/* A page-programmed device: two slots, 16-byte program unit, erased to 0xFF. */
typedef struct eeprom {
    uint8_t *cells;
    size_t slot_len;
    uint32_t writes;
} eeprom;

static int32_t eeprom_read(void *ctx, uint32_t slot, size_t off, uint8_t *out, size_t len) {
    eeprom *e = ctx;
    if (slot > 1 || off > e->slot_len || len > e->slot_len - off) return -1;
    memcpy(out, e->cells + slot * e->slot_len + off, len);
    return 0;
}

static int32_t eeprom_write(void *ctx, uint32_t slot, size_t off, const uint8_t *data,
                            size_t len) {
    eeprom *e = ctx;
    if (slot > 1 || off % GRANULE || len % GRANULE || off > e->slot_len ||
        len > e->slot_len - off)
        return -1;
    memcpy(e->cells + slot * e->slot_len + off, data, len);
    e->writes += 1;
    return 0;
}

static int32_t eeprom_erase(void *ctx, uint32_t slot) {
    eeprom *e = ctx;
    if (slot > 1) return -1;
    memset(e->cells + slot * e->slot_len, 0xFF, e->slot_len);
    return 0;
}

/* The storage description of kind `kind` ("ram" or "eeprom"), its memory from `mem`. */
static shm_storage storage_of(const char *kind, eeprom *dev) {
    shm_storage s;
    memset(&s, 0, sizeof s);
    size_t slot = shm_vent_slot_bytes();
    if (strcmp(kind, "ram") == 0) {
        s.mapped = mem(2 * slot, 8);
        s.mapped_len = 2 * slot;
        s.granule = 1;
        if (!s.mapped) exit(1);
        return s;
    }
    if (strcmp(kind, "eeprom") != 0) {
        fprintf(stderr, "unknown storage %s (ram or eeprom)\n", kind);
        exit(2);
    }
    dev->slot_len = (slot + GRANULE - 1) / GRANULE * GRANULE;
    dev->cells = mem(2 * dev->slot_len, 8);
    if (!dev->cells) exit(1);
    memset(dev->cells, 0xFF, 2 * dev->slot_len);
    s.granule = GRANULE;
    s.persistent = 1;
    s.ctx = dev;
    s.slot_len = dev->slot_len;
    s.read = eeprom_read;
    s.write = eeprom_write;
    s.erase = eeprom_erase;
    s.scratch_len = shm_vent_scratch_bytes();
    s.scratch = mem(s.scratch_len, 8);
    if (!s.scratch) exit(1);
    return s;
}

/* ---- the trace ----------------------------------------------------------------------------- */

typedef struct tracer {
    uint64_t ep;
} tracer;

static void on_event(void *ctx, const shm_event *e) {
    const tracer *t = ctx;
    unsigned long long ep = (unsigned long long)t->ep;
    if (e->kind == SHM_EVENT_KIND_START) {
        printf("INIT cfg=vent ep=%llu digest=0x%08" PRIx32 "\n", ep, e->digest);
        return;
    }
    printf("STEP cfg=vent ep=%llu t=%" PRIu32 " a=%u r=%lld digest=0x%08" PRIx32
           " sims=%" PRIu32 " nodes=%" PRIu32 " edges=%" PRIu32 " parts=%" PRIu32
           " depth=%" PRIu32 " full=%" PRIu32,
           ep, e->t, (unsigned)e->action, milli(e->reward), e->digest, e->simulations, e->nodes,
           e->edges, e->particles, e->max_depth, e->arena_full);
    const char *fb = fallback_name(e->fallback);
    if (fb) printf(" fallback=%s", fb);
    if (e->deprived) fputs(" deprived", stdout);
    if (e->refused != SHM_STATUS_OK) printf(" refused=%d/%d", (int)e->refused, (int)e->refused_detail);
    if (e->unsaved != SHM_STATUS_OK) printf(" unsaved=%d", (int)e->unsaved);
    if (e->recovered != SHM_STATUS_OK) printf(" recovered=%d", (int)e->recovered);
    if (e->unrecovered) fputs(" unrecovered", stdout);
    if (e->blocked) fputs(" blocked", stdout);
    putchar('\n');
}

static void episode_line(uint64_t ep, const shm_summary *s) {
    printf("EPISODE cfg=vent ep=%llu steps=%" PRIu32 " ret=%lld ret_bits=0x%08" PRIx32
           " total=%lld terminated=%u deprived=%" PRIu32 " plan_failed=%" PRIu32 "\n",
           (unsigned long long)ep, s->steps, milli(s->discounted_return),
           float_bits(s->discounted_return), milli(s->total_reward), (unsigned)s->terminated,
           s->deprivations, s->plan_failures);
}

/* A block of the agent's size and alignment, cleared (the block contract). */
static void *new_block(void) {
    void *b = mem(shm_vent_block_size(), shm_vent_block_align());
    if (!b) {
        fprintf(stderr, "no memory for a block of %lu bytes\n", (unsigned long)shm_vent_block_size());
        exit(1);
    }
    return b;
}

/* Episode `ep`'s agent block and world block from the firmware's seeds. */
static void start(void *agent, void *world, uint64_t ep, uint64_t *agent_seed) {
    uint64_t ws = 0, as = 0;
    check(shm_episode_seeds(shm_vent_run_seed(), ep, &ws, &as), "episode_seeds");
    check(shm_vent_init(agent, shm_vent_block_size(), as), "init");
    check(shm_vent_init(world, shm_vent_block_size(), 0), "init world");
    check(shm_vent_world_start(world, ws), "world_start");
    *agent_seed = as;
}

/* Episodes 0..episodes-1 with checkpoints in `storage_kind`. */
static int run_episodes(const char *storage_kind, uint64_t episodes) {
    eeprom dev = {0};
    shm_storage storage = storage_of(storage_kind, &dev);
    void *agent = new_block(), *world = new_block();
    vehicle v = {world, 0, UINT32_MAX, 0};
    shm_platform platform = platform_of(&v);
    tracer tr = {0};
    for (uint64_t ep = 0; ep < episodes; ep++) {
        uint64_t seed = 0;
        start(agent, world, ep, &seed);
        v.executed = 0;
        tr.ep = ep;
        shm_summary s;
        check(shm_vent_mission_run(agent, (uint32_t)ep, seed, &platform, &storage, on_event, &tr,
                                   &s),
              "mission_run");
        if (v.kicks < s.steps) {
            fprintf(stderr, "watchdog kicked %u times for %u steps\n", (unsigned)v.kicks,
                    (unsigned)s.steps);
            return 1;
        }
        v.kicks = 0;
        episode_line(ep, &s);
    }
    release(storage.mapped);
    release(storage.scratch);
    release(dev.cells);
    release(agent);
    release(world);
    return 0;
}

/* Episode 0 with its platform failing at step `at`, then boot and resume. */
static int resume_check(const char *storage_kind, uint32_t at) {
    eeprom dev = {0};
    shm_storage storage = storage_of(storage_kind, &dev);
    void *agent = new_block(), *world = new_block();
    vehicle v = {world, 0, at, 0};
    shm_platform platform = platform_of(&v);
    tracer tr = {0};
    uint64_t seed = 0;
    start(agent, world, 0, &seed);
    shm_status st = shm_vent_mission_run(agent, 0, seed, &platform, &storage, on_event, &tr, NULL);
    if (st != SHM_STATUS_PLATFORM_FAILED) {
        fprintf(stderr, "the failing platform gave %s\n", shm_status_message(st));
        return 1;
    }
    /* The "reset": the agent's block is lost (cleared); the world, being the world, is not.
     * Boot finds the last committed step, resume goes on from it. */
    memset(agent, 0, shm_vent_block_size());
    check(shm_vent_init(agent, shm_vent_block_size(), 12345), "init after reset");
    shm_found found;
    check(shm_vent_mission_boot(&storage, SHM_RESET_CAUSE_WATCHDOG, &found), "mission_boot");
    if (found.episode != 0 || found.t != at || found.resumes != 0) {
        fprintf(stderr, "boot found episode %u step %u resumes %u\n", (unsigned)found.episode,
                (unsigned)found.t, (unsigned)found.resumes);
        return 1;
    }
    v.fail_at = UINT32_MAX;
    uint32_t ep = 99;
    shm_summary s;
    check(shm_vent_mission_resume(agent, &platform, &storage, on_event, &tr, &ep, &s),
          "mission_resume");
    episode_line(ep, &s);
    release(storage.mapped);
    release(storage.scratch);
    release(dev.cells);
    release(agent);
    release(world);
    return 0;
}

#ifdef SHM_FIRMWARE
/* Opens the semihosting standard streams (newlib's librdimon; rv32/semihost.c on picolibc). */
extern void initialise_monitor_handles(void);

int main(void) {
    initialise_monitor_handles();
    int rc = run_episodes("ram", 20);
    arena_reset();
    if (rc == 0) rc = resume_check("eeprom", 10);
    fflush(stdout);
    return rc;
}
#else
int main(int argc, char **argv) {
    if (argc >= 3 && strcmp(argv[1], "run") == 0)
        return run_episodes(argv[2], argc > 3 ? strtoull(argv[3], NULL, 10) : 20);
    if (argc >= 4 && strcmp(argv[1], "resume") == 0)
        return resume_check(argv[2], (uint32_t)strtoul(argv[3], NULL, 10));
    fprintf(stderr, "usage: %s run <ram|eeprom> [episodes] | resume <ram|eeprom> <at>\n", argv[0]);
    return 2;
}
#endif
