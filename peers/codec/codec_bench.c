/* The lcm-gen C side of peers/codec/run: times encode + decode of robot_state_t and
 * mocap_scene_t with the C code Debian's `lcm-gen -c` writes for lcmtypes/lcm/*.lcm.
 *
 * Usage: codec_bench DIR REPS TARGET_MS. DIR holds the messages our Rust codec encoded
 * (<message>.bin, from `codec_bench --dump`); each is decoded once, and must encode again to
 * the same bytes, so that both sides time the same field values. Each repetition is a timed
 * loop doing what a publisher and a subscriber do per message: compute the encoded size,
 * encode into one reused buffer, decode it, and free what the decoder allocated. Prints one
 * JSON object per message: {"message": "robot_state_t", "bytes": N, "ns": [per rep...]}.
 * With CODEC_BENCH_ITERS=N in the environment, each repetition is N operations instead, with
 * no calibration (for counting instructions under valgrind, where time is no guide). */

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "grasp_mocap_scene_t.h"
#include "grasp_robot_state_t.h"

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

static uint8_t *read_file(const char *dir, const char *name, int *len)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s.bin", dir, name);
    FILE *f = fopen(path, "rb");
    if (!f) {
        perror(path);
        exit(1);
    }
    uint8_t *buf = malloc(1 << 20);
    *len = (int)fread(buf, 1, 1 << 20, f);
    fclose(f);
    return buf;
}

/* Keeps the compiler from dropping work whose result is otherwise unused. */
static void clobber(void *p) { __asm__ volatile("" : : "g"(p) : "memory"); }

/* Defines bench_<T>(dir, reps, target): the same steps for each generated type T. */
#define DEFINE_BENCH(T, NAME)                                                                  \
    static void bench_##T(const char *dir, int reps, double target)                            \
    {                                                                                          \
        int len;                                                                               \
        uint8_t *data = read_file(dir, NAME, &len);                                            \
        T msg;                                                                                 \
        if (T##_decode(data, 0, len, &msg) != len) {                                           \
            fprintf(stderr, "codec_bench: %s.bin does not decode\n", NAME);                    \
            exit(1);                                                                           \
        }                                                                                      \
        int cap = T##_encoded_size(&msg);                                                      \
        uint8_t *buf = malloc((size_t)cap);                                                    \
        if (T##_encode(buf, 0, cap, &msg) != len || memcmp(buf, data, (size_t)len) != 0) {     \
            fprintf(stderr, "codec_bench: %s does not encode to the same bytes\n", NAME);      \
            exit(1);                                                                           \
        }                                                                                      \
        long iters = 1;                                                                        \
        double per_op;                                                                         \
        const char *fixed = getenv("CODEC_BENCH_ITERS");                                       \
        for (; !fixed;) { /* calibrate (and warm up): double until a tenth of the target */    \
            double t0 = now_s();                                                               \
            for (long i = 0; i < iters; i++) {                                                 \
                T *m = &msg;                                                                   \
                clobber(m);                                                                    \
                int size = T##_encoded_size(m);                                                \
                if (size > cap) {                                                              \
                    cap = size;                                                                \
                    buf = realloc(buf, (size_t)cap);                                           \
                }                                                                              \
                int n = T##_encode(buf, 0, cap, m);                                            \
                T back;                                                                        \
                if (T##_decode(buf, 0, n, &back) < 0) exit(1);                                 \
                clobber(&back);                                                                \
                T##_decode_cleanup(&back);                                                     \
            }                                                                                  \
            double t = now_s() - t0;                                                           \
            if (t >= target / 10) {                                                            \
                per_op = t / (double)iters;                                                    \
                break;                                                                         \
            }                                                                                  \
            iters *= 2;                                                                        \
        }                                                                                      \
        iters = fixed ? atol(fixed) : (long)(target / per_op);                                 \
        if (iters < 1) iters = 1;                                                              \
        printf("{\"message\": \"%s\", \"bytes\": %d, \"ns\": [", NAME, len);                   \
        for (int r = 0; r < reps; r++) {                                                       \
            double t0 = now_s();                                                               \
            for (long i = 0; i < iters; i++) {                                                 \
                T *m = &msg;                                                                   \
                clobber(m);                                                                    \
                int size = T##_encoded_size(m);                                                \
                if (size > cap) {                                                              \
                    cap = size;                                                                \
                    buf = realloc(buf, (size_t)cap);                                           \
                }                                                                              \
                int n = T##_encode(buf, 0, cap, m);                                            \
                T back;                                                                        \
                if (T##_decode(buf, 0, n, &back) < 0) exit(1);                                 \
                clobber(&back);                                                                \
                T##_decode_cleanup(&back);                                                     \
            }                                                                                  \
            double t = now_s() - t0;                                                           \
            printf("%s%.1f", r ? ", " : "", t / (double)iters * 1e9);                          \
        }                                                                                      \
        printf("]}\n");                                                                        \
        T##_decode_cleanup(&msg);                                                              \
        free(buf);                                                                             \
        free(data);                                                                            \
    }

DEFINE_BENCH(grasp_robot_state_t, "robot_state_t")
DEFINE_BENCH(grasp_mocap_scene_t, "mocap_scene_t")

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: codec_bench DIR REPS TARGET_MS\n");
        return 2;
    }
    int reps = atoi(argv[2]);
    double target = atof(argv[3]) / 1000.0;
    bench_grasp_robot_state_t(argv[1], reps, target);
    bench_grasp_mocap_scene_t(argv[1], reps, target);
    return 0;
}
