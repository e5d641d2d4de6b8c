/* Distance-map row, the peer: MuJoCo's mj_multiRay on the same scene (built as MJCF by
 * peers/distance_map/run) and the same rays. Usage: mujoco_rays SCENE.xml RAYS.txt
 * RAYS.txt: "NPOINTS NRAYS REPS ITERS CAP", then per point the origin (3 numbers) and NRAYS
 * unit directions (3 numbers each). Per repetition, ITERS maps: for every point one
 * mj_multiRay of its NRAYS rays with cutoff CAP (static geoms included), the point's distance
 * the smallest hit, CAP when none. Prints {"peer_ns": [ns per map ...], "distances": [...]}. */
#include <mujoco/mujoco.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec * 1e9 + t.tv_nsec;
}

int main(int argc, char** argv) {
  if (argc != 3) {
    fprintf(stderr, "usage: mujoco_rays SCENE.xml RAYS.txt\n");
    return 2;
  }
  char err[1000];
  mjModel* m = mj_loadXML(argv[1], NULL, err, sizeof err);
  if (!m) {
    fprintf(stderr, "mujoco_rays: %s\n", err);
    return 3;
  }
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  FILE* f = fopen(argv[2], "r");
  int np, nr, reps, iters;
  double cap;
  if (fscanf(f, "%d %d %d %d %lf", &np, &nr, &reps, &iters, &cap) != 5) return 4;
  double* org = malloc(sizeof(double) * 3 * np);
  double* dirs = malloc(sizeof(double) * 3 * np * nr);
  for (int i = 0; i < np; ++i) {
    for (int k = 0; k < 3; ++k)
      if (fscanf(f, "%lf", &org[3 * i + k]) != 1) return 4;
    for (int k = 0; k < 3 * nr; ++k)
      if (fscanf(f, "%lf", &dirs[3 * nr * i + k]) != 1) return 4;
  }
  fclose(f);
  int* geomid = malloc(sizeof(int) * nr);
  double* dist = malloc(sizeof(double) * nr);
  double* out = malloc(sizeof(double) * np);
  double* ns = malloc(sizeof(double) * reps);
  for (int r = -1; r < reps; ++r) { /* r = -1: warm-up */
    double t0 = now_ns();
    for (int it = 0; it < iters; ++it)
      for (int i = 0; i < np; ++i) {
        mj_multiRay(m, d, &org[3 * i], &dirs[3 * nr * i], NULL, 1, -1, geomid, dist, NULL, nr, cap);
        double best = cap;
        for (int k = 0; k < nr; ++k)
          if (dist[k] >= 0 && dist[k] < best) best = dist[k];
        out[i] = best;
      }
    if (r >= 0) ns[r] = (now_ns() - t0) / iters;
  }
  printf("{\"mujoco\": \"%s\", \"peer_ns\": [", mj_versionString());
  for (int r = 0; r < reps; ++r) printf("%s%.1f", r ? ", " : "", ns[r]);
  printf("], \"distances\": [");
  for (int i = 0; i < np; ++i) printf("%s%.17g", i ? ", " : "", out[i]);
  printf("]}\n");
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
