/* An experiment's preload library, not part of the build (docs/benchmarks.md, "A peer"): every
 * allocation of 64 KiB or more starts k * STAGGER_LINES cache lines (default 11) past a page
 * boundary, k counting those allocations, so that large arrays do not all start at the same
 * address modulo 4 KiB as mmap gives them (16 bytes past a page). Only malloc and free are
 * replaced, which is what operator new and std::vector use here.
 *   gcc -O2 -shared -fPIC benchmarks/peer/stagger_malloc.c -o stagger.so -ldl
 *   LD_PRELOAD=./stagger.so build-test/benchmarks/skin_steps 30 5000 float grid
 * STAGGER_LINES=0 puts every large array at a page boundary. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdint.h>
#include <stdlib.h>

static void* (*real_malloc)(size_t);
static void (*real_free)(void*);
static unsigned counter;
#define MAGIC 0x5a5a5a5a5a5a5a5aull

static long step_lines(void) {
  const char* s = getenv("STAGGER_LINES");
  return s ? atol(s) : 11;
}

void* malloc(size_t n) {
  if (!real_malloc) real_malloc = (void* (*)(size_t))dlsym(RTLD_NEXT, "malloc");
  if (n < 65536) return real_malloc(n);
  const size_t off = ((size_t)(counter++ * step_lines()) % 64) * 64;
  char* raw = real_malloc(n + 2 * 4096 + 64);
  if (!raw) return 0;
  const uintptr_t page = ((uintptr_t)raw + 64 + 4095) & ~(uintptr_t)4095; /* room for the header */
  char* p = (char*)(page + off);
  ((uint64_t*)p)[-1] = MAGIC;
  ((void**)p)[-2] = raw;
  return p;
}

void free(void* p) {
  if (!real_free) real_free = (void (*)(void*))dlsym(RTLD_NEXT, "free");
  if (!p) return;
  if (((uint64_t*)p)[-1] == MAGIC) {
    void* raw = ((void**)p)[-2];
    ((uint64_t*)p)[-1] = 0;
    real_free(raw);
    return;
  }
  real_free(p);
}
