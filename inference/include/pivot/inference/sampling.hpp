// Farthest-point sampling and ball query over fp32 point sets, bit for bit as docs/inference.md
// specifies (the training tool runs these same functions, so both sides group identically).
#pragma once

namespace pivot::inference {

/// Farthest-point sampling. `xyz`: n × 3 row-major positions (metres, any frame). Writes m indices
/// into `out` (m ints): out[0] = 0; each next index is the point with the largest squared distance
/// (fp32, dx*dx + dy*dy + dz*dz in that order) to its nearest already chosen sample, ties to the
/// lowest index. Requires 1 <= m <= n (checked with assert; callers validate user input first).
/// The running minimum distances live on the stack for n <= 4096 (no heap allocation) and in a
/// temporary vector otherwise.
void farthest_point_sample(const float* xyz, int n, int m, int* out);

/// As above with caller-owned scratch of at least n floats (used by the engine's workspace).
void farthest_point_sample(const float* xyz, int n, int m, int* out, float* scratch);

/// Ball query. For each of the m centroid indices `centroids[i]` (into `xyz`, n × 3 row-major),
/// scans the n candidates in index order and takes those with squared distance <= radius*radius
/// (fp32, radius squared in fp32, same distance expression as FPS) until k are found; remaining
/// slots repeat the first one found. Writes m × k indices (row-major) into `out`. Requires n >= 1,
/// k >= 1 and every centroid in [0, n) (the centroid itself is then always found).
void ball_query(const float* xyz, int n, const int* centroids, int m, float radius, int k,
                int* out);

}  // namespace pivot::inference
