/*
 * npid_table.h - a table reference in C: q_d(t), dq_d/dt(t) of a cubic spline.
 *
 * The spline is fmu_ctrl/controllers/reference.py's TableReference (scipy's
 * CubicSpline, not-a-knot ends), handed over as its knots and its
 * piecewise-polynomial coefficients; the evaluation is TableReference's
 * evaluate_floats in the same order of operations (piece by bisection,
 * Horner's rule), so the two agree to rounding.  No allocation: the caller owns
 * the arrays.  See docs/theory.md section 12.
 */
#ifndef NPID_TABLE_H
#define NPID_TABLE_H

typedef struct {
    int pieces;                 /* k - 1 for k knots */
    const double *knots;        /* k increasing times */
    const double *coefficients; /* [piece][joint][4], highest power first */
} NpidTable;

/* q_d(t) and dq_d/dt(t) of every joint; outside the knots the end pieces extend. */
void npid_table_reference(const NpidTable *table, int joints, double t, double *q_ref,
                          double *qd_ref);

#endif /* NPID_TABLE_H */
