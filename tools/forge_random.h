/* forge_random.h - the attack tools' random numbers (rig-probeforge, rig-busforge): xorshift64*,
 * the same draws on every run from the tool's seed, so that an attack can be replayed. */
#ifndef HILRIG_FORGE_RANDOM_H
#define HILRIG_FORGE_RANDOM_H

#include <stdint.h>

static inline uint64_t forge_random(uint64_t *state)
{
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    return *state * 2685821657736338717ull;
}

#endif
