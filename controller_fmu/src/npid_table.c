/*
 * npid_table.c - the table reference's spline evaluation (npid_table.h).
 */
#include "npid_table.h"

/* The piece holding t: the last knot at or before t, within [0, pieces - 1]
 * (bisect_right(knots, t) - 1, clamped, as evaluate_floats finds it). */
static int piece_at(const NpidTable *table, double t)
{
    int lo = 0, hi = table->pieces + 1; /* knots[0 .. lo) <= t < knots[hi ..) */

    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        if (t < table->knots[mid]) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo -= 1;
    if (lo < 0) {
        return 0;
    }
    return lo < table->pieces ? lo : table->pieces - 1;
}

void npid_table_reference(const NpidTable *table, int joints, double t, double *q_ref,
                          double *qd_ref)
{
    int j = piece_at(table, t), i;
    double dt = t - table->knots[j];
    const double *c = table->coefficients + (long)j * joints * 4;

    for (i = 0; i < joints; i++, c += 4) {
        q_ref[i] = ((c[0] * dt + c[1]) * dt + c[2]) * dt + c[3];
        qd_ref[i] = (3.0 * c[0] * dt + 2.0 * c[1]) * dt + c[2];
    }
}
