/*
 * plant.c: see plant.h. Section numbers refer to the design note
 * (shared/design/physics.md); the per-step order is that of §3.4.
 */
#include <math.h>
#include <string.h>

#include "caster_kinematics.h" /* as_core's: wrap_angle, wheel and swivel-point maps */
#include "plant.h"

#define STUCK_SPEED 1e-9 /* m/s: a caster slower than this is reported stuck */

static double sgn(double x) { return (x > 0.0) - (x < 0.0); }
static double clip(double x, double lim) { return x > lim ? lim : (x < -lim ? -lim : x); }

/* ------------------------------------------------------- normal forces §4.4 */

static int solve3(double A[3][3], const double rhs[3], double x[3]) {
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                 A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (fabs(det) < 1e-300) return 0;
    for (int col = 0; col < 3; col++) { /* Cramer's rule */
        double B[3][3];
        memcpy(B, A, sizeof B);
        for (int r = 0; r < 3; r++) B[r][col] = rhs[r];
        x[col] = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) -
                  B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0]) +
                  B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0])) / det;
    }
    return 1;
}

/* The normal forces for a CoG at (x_G, y_G) in the plane (the static one,
   or the effective one of the load transfer). */
static int normal_forces_for(const PlantParams *p, const double phi[N_CASTERS], double x_G,
                             double y_G, double F_N[N_SUPPORTS]) {
    /* A rigid plate on six vertical springs: the driven wheels with weight
       k_D = 2 f_D / (1 - f_D), the caster contact points (trailing their
       swivel axes by the trail) with weight 1. Minimum-energy solution; a
       support that would pull is dropped and the rest solved again. */
    double px[N_SUPPORTS], py[N_SUPPORTS], k[N_SUPPORTS];
    int active[N_SUPPORTS];
    const double k_D = 2.0 * p->f_D / (1.0 - p->f_D);
    px[0] = 0.0; py[0] = 0.5 * p->gauge; k[0] = k_D;
    px[1] = 0.0; py[1] = -0.5 * p->gauge; k[1] = k_D;
    for (int i = 0; i < N_CASTERS; i++) {
        px[2 + i] = p->caster_x[i] - p->trail * cos(phi[i]);
        py[2 + i] = p->caster_y[i] - p->trail * sin(phi[i]);
        k[2 + i] = 1.0;
    }
    for (int j = 0; j < N_SUPPORTS; j++) active[j] = 1;
    const double weight = p->m * p->g0;
    const double rhs[3] = {weight, weight * x_G, weight * y_G};
    int n_active = N_SUPPORTS;
    for (;;) {
        double A[3][3] = {{0}};
        for (int j = 0; j < N_SUPPORTS; j++) {
            if (!active[j]) continue;
            const double v[3] = {1.0, px[j], py[j]};
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) A[r][c] += k[j] * v[r] * v[c];
        }
        double c[3];
        if (!solve3(A, rhs, c)) break;
        int worst = -1;
        double most_negative = 0.0;
        for (int j = 0; j < N_SUPPORTS; j++) {
            F_N[j] = active[j] ? k[j] * (c[0] + c[1] * px[j] + c[2] * py[j]) : 0.0;
            if (F_N[j] < most_negative) { most_negative = F_N[j]; worst = j; }
        }
        if (worst < 0) return n_active;
        active[worst] = 0;
        n_active--;
        if (n_active < 3) break;
    }
    for (int j = 0; j < N_SUPPORTS; j++) F_N[j] = NAN;
    return 0;
}

int plant_normal_forces(const PlantParams *p, const double phi[N_CASTERS],
                        double F_N[N_SUPPORTS]) {
    return normal_forces_for(p, phi, p->x_G, p->y_G, F_N);
}

int plant_normal_forces_accelerated(const PlantParams *p, const double phi[N_CASTERS],
                                    double a_x, double a_y, double F_N[N_SUPPORTS]) {
    /* Moment balance about the ground under the CoG: the inertial force
       -m a acts at the height z_G, so sum F_j x_j = m (g0 x_G - a_x z_G) and
       likewise in y, while sum F_j = m g0 is unchanged (docs/compliance.md §3). */
    const double x_eff = p->x_G - a_x * p->z_G / p->g0;
    const double y_eff = p->y_G - a_y * p->z_G / p->g0;
    return normal_forces_for(p, phi, x_eff, y_eff, F_N);
}

/* --------------------------------------------------------- contact law §3.4 */

/* The impulse p that solves w+ = w0 + p/m_j with the friction force of the
   row's monotone law F(w) = F_c + min(k_v |w|, F_v) (set-valued at 0). */
static double solve1d(double w0, double m_j, double h, double F_c, double k_v, double F_v) {
    const double a = fabs(w0);
    if (a * m_j <= h * F_c) return -m_j * w0; /* stick: w+ = 0 */
    const double s = sgn(w0);
    double wp = (a - h * F_c / m_j) / (1.0 + h * k_v / m_j); /* unsaturated slip */
    if (k_v * wp > F_v) wp = a - h * (F_c + F_v) / m_j;      /* saturated slip */
    return m_j * (s * wp - w0);
}

typedef struct {
    double J[5], MJ[5]; /* row and M^-1 row */
    double m_j, b, F_c, k_v, F_v;
} Row;

static double dot5(const double a[5], const double b[5]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4];
}

static void add5(double q[5], const double d[5], double scale) {
    for (int k = 0; k < 5; k++) q[k] += d[k] * scale;
}

static void finish_row(Row *r, const double Minv[5]) {
    double inv = 0.0;
    for (int k = 0; k < 5; k++) {
        r->MJ[k] = r->J[k] * Minv[k];
        inv += r->J[k] * r->MJ[k];
    }
    r->m_j = 1.0 / inv;
}

/* ----------------------------------------- elastic drive train (compliance.md §2) */

/* One drive with compliance = 1: the motor (inertia J_motor, the PI or the
   given torque, the drive friction b_w) tied to the wheel (J_w - J_motor) by
   the twist spring-damper (k_drive, c_drive), all implicit in this step:
     J_m (u - u0) = h T(u) - h b_w u0 - P,     P = h (k (twist + h (u - v)) + c (u - v)),
     T(u) = clip(K_p (Omega_des - u) + K_i iota, +-T_max),
   with u, v the motor and wheel rates at the step's end and P the impulse
   the drive train passes to the wheel. The motor's speed loop is stiff
   (K_p / J_motor = 1500 1/s > 1/h): explicit, it would ring from step to
   step and diverge at h > 2 J_motor / K_p. */
typedef struct {
    double J_wheel, C, h_k_twist, a0, tau0, T_given;
    int controlled;
    double u, T, T_u;  /* the last solve's motor rate, torque and unclipped controller torque */
} Drive;

static void drive_begin(const PlantParams *p, const PlantState *s, int w, int torque_mode,
                        double Omega_des, double T_given, Drive *d) {
    const double h = p->h, u0 = s->Omega_m[w];
    d->J_wheel = p->J_w - p->J_motor;
    d->C = p->c_drive + h * p->k_drive;
    d->h_k_twist = h * p->k_drive * s->twist[w];
    d->a0 = p->J_motor * u0 - h * p->b_w * u0 - d->h_k_twist;
    d->controlled = !torque_mode;
    d->tau0 = p->K_p * Omega_des + p->K_i * s->iota[w];
    d->T_given = T_given;
    d->u = u0;
    d->T = d->T_u = torque_mode ? T_given : 0.0;
}

/* The impulse P such that the wheel's rate v = w0 + P / J_wheel and the
   motor's u satisfy the equations above (w0: the wheel's rate without P).
   Eliminating v leaves one equation in u, linear where the controller is
   not saturated and linear where it is; the root is unique (the left side
   rises with u), so the unsaturated candidate stands if its torque is
   within the limit, and otherwise the saturated one on that side. */
static double drive_solve(const PlantParams *p, Drive *d, double w0, double h) {
    const double Jw = d->J_wheel, hC = h * d->C;
    /* the wheel's equation gives v = beta + gamma u */
    const double beta = (Jw * w0 + d->h_k_twist) / (Jw + hC), gamma = hC / (Jw + hC);
    /* the motor's: base u - h T(u) = rhs */
    const double base = p->J_motor + hC - hC * gamma, rhs = d->a0 + hC * beta;
    double u;
    if (d->controlled) {
        u = (rhs + h * d->tau0) / (base + h * p->K_p);
        d->T_u = d->tau0 - p->K_p * u;
        if (fabs(d->T_u) <= p->T_max) {
            d->T = d->T_u;
        } else {
            d->T = sgn(d->T_u) * p->T_max;
            u = (rhs + h * d->T) / base;
        }
    } else {
        d->T = d->T_u = d->T_given;
        u = (rhs + h * d->T) / base;
    }
    d->u = u;
    return Jw * (beta + gamma * u - w0);
}

/* ------------------------------------------------------------------ step */

int plant_step(const PlantParams *p, PlantState *s, int command_mode, double a, double b) {
    const double h = p->h;
    const double half_gauge = 0.5 * p->gauge;
    if (!isfinite(a) || !isfinite(b)) return PLANT_BAD_COMMAND;

    /* 3. Normal forces from the caster angles, first: a CoG the supports
       cannot carry is refused before any state changes. With the load
       transfer, under the last step's acceleration (one step behind, as the
       laws of step 5 use start-of-step values). */
    double F_N[N_SUPPORTS];
    if (!plant_normal_forces(p, s->phi, F_N)) return PLANT_NO_SUPPORT;
    if (p->load_transfer &&
        !plant_normal_forces_accelerated(p, s->phi, s->a_G[0], s->a_G[1], F_N))
        return PLANT_TIPS;
    memcpy(s->F_N, F_N, sizeof F_N);

    /* 1-2. Engine driver: a PI speed controller per wheel, torque clipped at
       the wheel, clamping anti-windup. With elastic drive trains the
       controller acts on the motor and is solved with it in step 7. */
    double T[2] = {0.0, 0.0};
    double Omega_des[2] = {0.0, 0.0};
    if (command_mode == PLANT_TORQUE) {
        T[0] = a;
        T[1] = b;
    } else {
        wheel_speeds(a, b, p->gauge, p->r_w, &Omega_des[0], &Omega_des[1]);
        if (!p->compliance) {
            for (int w = 0; w < 2; w++) {
                const double e = Omega_des[w] - s->Omega[w];
                const double T_u = p->K_p * e + p->K_i * s->iota[w];
                T[w] = clip(T_u, p->T_max);
                if (!(fabs(T_u) > p->T_max && sgn(e) == sgn(T_u))) s->iota[w] += h * e;
            }
        }
    }
    Drive drives[2];
    if (p->compliance)
        for (int w = 0; w < 2; w++)
            drive_begin(p, s, w, command_mode == PLANT_TORQUE, Omega_des[w], T[w], &drives[w]);

    /* 5. Rows and laws from the start-of-step velocities. */
    const double I_z = p->m * p->k_z * p->k_z;
    double Minv[5] = {1.0 / p->m, 1.0 / p->m, 1.0 / I_z, 1.0 / p->J_w, 1.0 / p->J_w};
    if (p->compliance) Minv[3] = Minv[4] = 1.0 / (p->J_w - p->J_motor); /* the wheel's share */
    const double c = cos(s->theta), sn = sin(s->theta);
    const double s_rep = sqrt(p->l_cp * p->l_cp + p->w_cp * p->w_cp) / sqrt(12.0);
    const double d = p->trail;
    Row rows[N_ROWS + 2];
    for (int i = 0; i < N_CASTERS; i++) {
        Row *r = &rows[i];
        const double rbx = p->caster_x[i] - p->x_G, rby = p->caster_y[i] - p->y_G;
        const double rx = c * rbx - sn * rby, ry = sn * rbx + c * rby;
        const double ang = s->theta + s->phi[i];
        const double ex = cos(ang), ey = sin(ang), nx = -ey, ny = ex;
        double vSx, vSy;
        swivel_velocity(s->Vx, s->omega, rx, ry, s->Vy, &vSx, &vSy);
        const double w_c = (vSx * ex + vSy * ey) / p->r_c;
        /* eqs. (7), (9), (8) in lateral-velocity form (§3.3) */
        const double T_max = s->F_N[2 + i] * p->mu_bore * s_rep;
        const double T_stic = fmax(0.0, T_max - p->k_stic * fabs(w_c));
        r->F_c = T_stic / d;
        r->F_v = (T_max - T_stic) / d;
        r->k_v = p->k_stic * fabs(w_c) <= T_max
                     ? p->k_stic * s_rep / (d * d * p->lambda_lim * p->r_c)
                     : T_max * s_rep / (d * d * p->lambda_lim * p->r_c * fabs(w_c));
        r->J[0] = nx; r->J[1] = ny; r->J[2] = rx * ny - ry * nx; r->J[3] = 0.0; r->J[4] = 0.0;
        /* floor roughness: seeded lateral micro-slip of the patch (§3.5) */
        r->b = s->xi[i] * hypot(vSx, vSy);
        finish_row(r, Minv);
    }
    for (int w = 0; w < 2; w++) {
        const double cbx = -p->x_G, cby = (w == 0 ? half_gauge : -half_gauge) - p->y_G;
        const double cx = c * cbx - sn * cby, cy = sn * cbx + c * cby;
        const double mu = s->sliding[w] ? p->mu_S : p->mu_A;
        const double F_v = mu * s->F_N[w];
        const double v_adh = fmax(p->s_adh * fabs(p->r_w * s->Omega[w]), p->v_adh_min);
        Row *lon = &rows[4 + 2 * w], *lat = &rows[5 + 2 * w];
        lon->J[0] = c; lon->J[1] = sn; lon->J[2] = cx * sn - cy * c;
        lon->J[3] = w == 0 ? -p->r_w : 0.0; lon->J[4] = w == 1 ? -p->r_w : 0.0;
        lat->J[0] = -sn; lat->J[1] = c; lat->J[2] = cx * c + cy * sn; lat->J[3] = 0.0; lat->J[4] = 0.0;
        for (Row *r = lon; r <= lat; r++) {
            r->F_c = 0.0;
            r->F_v = F_v;
            r->k_v = F_v / v_adh;
            r->b = 0.0;
            finish_row(r, Minv);
        }
    }

    /* 6. Free velocity: the only applied forces act on the wheel inertias
       (with elastic drive trains, on the motors: the drive rows below). */
    double q[5] = {s->Vx, s->Vy, s->omega, s->Omega[0], s->Omega[1]};
    if (!p->compliance)
        for (int w = 0; w < 2; w++) q[3 + w] += h * (T[w] - p->b_w * q[3 + w]) / p->J_w;
    const int n_rows = p->compliance ? N_ROWS + 2 : N_ROWS;
    double imp[N_ROWS + 2];
    memcpy(imp, s->p, sizeof s->p);
    if (p->compliance)
        for (int w = 0; w < 2; w++) {
            Row *r = &rows[N_ROWS + w];
            memset(r, 0, sizeof *r);
            r->J[3 + w] = 1.0;
            finish_row(r, Minv);
            imp[N_ROWS + w] = h * s->T_drive[w]; /* warm start: the last step's */
        }

    /* 7. Projected Gauss-Seidel, warm-started with the last step's impulses. */
    for (int j = 0; j < n_rows; j++) add5(q, rows[j].MJ, imp[j]);
    int sweep = 0;
    while (sweep < p->pgs_sweeps) {
        sweep++;
        double max_dp = 0.0;
        for (int j = 0; j < n_rows; j++) {
            Row *r = &rows[j];
            const double w0 = dot5(r->J, q) - r->b - imp[j] / r->m_j;
            const double pn = j < N_ROWS ? solve1d(w0, r->m_j, h, r->F_c, r->k_v, r->F_v)
                                         : drive_solve(p, &drives[j - N_ROWS], w0, h);
            const double dp = pn - imp[j];
            add5(q, r->MJ, dp);
            imp[j] = pn;
            if (fabs(dp) > max_dp) max_dp = fabs(dp);
            if (j == 5 || j == 7) { /* a wheel's pair done: friction circle */
                const int w = (j - 5) / 2;
                const double lim = h * (s->sliding[w] ? p->mu_S : p->mu_A) * s->F_N[w];
                const double radius = hypot(imp[j - 1], imp[j]);
                if (radius > lim && radius > 0.0) {
                    const double scale = lim / radius;
                    for (int k = j - 1; k <= j; k++) {
                        const double change = imp[k] * (scale - 1.0);
                        add5(q, rows[k].MJ, change);
                        imp[k] += change;
                        if (fabs(change) > max_dp) max_dp = fabs(change);
                    }
                }
            }
        }
        if (max_dp < p->pgs_tolerance) break;
    }
    s->sweeps = sweep;
    memcpy(s->p, imp, sizeof s->p);
    const double Vx0 = s->Vx, Vy0 = s->Vy;
    s->Vx = q[0]; s->Vy = q[1]; s->omega = q[2]; s->Omega[0] = q[3]; s->Omega[1] = q[4];
    /* the motors: their rates and torques at the wheel rates the solve settled on */
    for (int w = 0; w < 2; w++) {
        if (p->compliance) {
            /* the drive rows come last in every sweep: their last solve is the final one */
            const Drive *dr = &drives[w];
            s->twist[w] += h * (dr->u - q[3 + w]);
            s->Omega_m[w] = dr->u;
            s->T_drive[w] = imp[N_ROWS + w] / h;
            T[w] = dr->T;
            if (dr->controlled) {
                const double e = Omega_des[w] - dr->u;
                if (!(fabs(dr->T_u) > p->T_max && sgn(e) == sgn(dr->T_u))) s->iota[w] += h * e;
            }
        } else {
            s->Omega_m[w] = q[3 + w];
            s->T_drive[w] = T[w];
        }
    }

    /* 8. Casters: swivel from the lateral velocity left, bore torque, mode. */
    for (int i = 0; i < N_CASTERS; i++) {
        const double w_lat = dot5(rows[i].J, q) - rows[i].b;
        s->phi[i] = wrap_angle(s->phi[i] + h * (w_lat / d - s->omega));
        s->T_bore[i] = d * imp[i] / h;
        s->mode[i] = fabs(w_lat) <= STUCK_SPEED ? 0 : (w_lat > 0.0 ? 1 : -1);
    }
    /* driven-wheel adhesion/sliding hysteresis on this step's combined slip */
    for (int w = 0; w < 2; w++) {
        const double sl = hypot(dot5(rows[4 + 2 * w].J, q), dot5(rows[5 + 2 * w].J, q));
        const double roll = fabs(p->r_w * s->Omega[w]);
        s->slip[w] = sl;
        if (!s->sliding[w] && sl > fmax(p->s_slide * roll, p->v_slide_min)) s->sliding[w] = 1;
        else if (s->sliding[w] && sl < fmax(p->s_adh * roll, p->v_adh_min)) s->sliding[w] = 0;
    }

    /* 9. Pose, semi-implicit: with the new velocities. */
    s->X += h * s->Vx;
    s->Y += h * s->Vy;
    s->theta += h * s->omega;
    s->t += h;

    /* 10. Outputs. */
    const double c1 = cos(s->theta), s1 = sin(s->theta);
    s->u = c1 * s->Vx + s1 * s->Vy;
    s->v_y = -s1 * s->Vx + c1 * s->Vy;
    /* the CoG's acceleration over this step, body frame (centripetal part included) */
    const double ax = (s->Vx - Vx0) / h, ay = (s->Vy - Vy0) / h;
    s->a_G[0] = c1 * ax + s1 * ay;
    s->a_G[1] = -s1 * ax + c1 * ay;
    const double K_I = p->N_g * p->k_t;
    for (int w = 0; w < 2; w++) {
        s->T[w] = T[w];
        s->I[w] = T[w] / K_I + p->I_0 * sgn(s->Omega[w]);
    }
    for (int i = 0; i < N_CASTERS; i++) {
        const double rbx = p->caster_x[i] - p->x_G, rby = p->caster_y[i] - p->y_G;
        const double rx = c1 * rbx - s1 * rby, ry = s1 * rbx + c1 * rby;
        const double ang = s->theta + s->phi[i];
        double vSx, vSy;
        swivel_velocity(s->Vx, s->omega, rx, ry, s->Vy, &vSx, &vSy);
        s->w_c[i] = (vSx * cos(ang) + vSy * sin(ang)) / p->r_c;
    }
    return PLANT_OK;
}
