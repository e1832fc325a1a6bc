/*
 * DevKitPlant: the vehicle model of as_sim.Plant as an FMU (FMI 2.0 and 3.0
 * co-simulation, with the fmi_adapter FMU SDK).
 *
 * Nothing of the physics is here: a step is plant_run_step (csrc/plant_run.c
 * over csrc/plant.c), the very C that as_sim.Plant calls through ctypes, so
 * that the FMU and the Python class give the same numbers bit for bit. This
 * file takes the parameters (their table is generated from
 * as_sim.params.PlantParams by generate.py), checks them at
 * exitInitializationMode, and reports the state as outputs, as
 * as_sim.engine_sim does for the engine-data and ground-truth messages.
 *
 * A communication step is a whole number of plant steps h with the command
 * (v_cmd, w_cmd) held; any other step is refused.
 */
#include <math.h>

#include "caster_kinematics.h" /* as_core's: AS_PI */
#include "devkit_plant_parameters.h"
#include "model.h"

#define RPM_PER_RAD_S (60.0 / (2.0 * AS_PI)) /* as as_sim.engine_sim.RPM_PER_RAD_S */
#define STEP_TOLERANCE 1e-9                   /* relative: a step this close to n h is n h */

static const char *const CASTER[N_CASTERS] = {"LF", "RF", "LB", "RB"};

void model_set_start_values(ModelInstance *m) {
    ModelData *d = &m->data;
    for (int k = 0; k < N_REALS; k++) d->r[k] = 0.0;
    for (int k = 0; k < N_INTEGERS; k++) d->i[k] = 0;
    for (int k = 0; k < N_PLANT_PARAMETERS; k++) {
        const PlantParameter *q = &PLANT_PARAMETERS[k];
        if (q->integer) d->i[q->index] = (int32_t)q->start;
        else d->r[q->index] = q->start;
    }
    d->started = false;
}

bool model_is_input(unsigned int vr) { return vr == VR_v_cmd || vr == VR_w_cmd; }

/* ------------------------------------------------------------ parameters */

static double value_of(const ModelData *d, const PlantParameter *q) {
    return q->integer ? (double)d->i[q->index] : d->r[q->index];
}

/* Each parameter within its range (the table's, which is PlantParams'). */
static bool ranges_hold(const ModelInstance *m) {
    bool ok = true;
    for (int k = 0; k < N_PLANT_PARAMETERS; k++) {
        const PlantParameter *q = &PLANT_PARAMETERS[k];
        const double x = value_of(&m->data, q);
        bool in = isfinite(x);
        if (q->has_low) in = in && (q->low_open ? x > q->low : x >= q->low);
        if (q->has_high) in = in && (q->high_open ? x < q->high : x <= q->high);
        ok = model_check_parameter(m, in, q->name, x, q->allowed) && ok;
    }
    return ok;
}

/* Signed distance of (px, py) from the line a -> b (> 0 on its left). */
static double left_of(double ax, double ay, double bx, double by, double px, double py) {
    const double ex = bx - ax, ey = by - ay;
    return (ex * (py - ay) - ey * (px - ax)) / hypot(ex, ey);
}

/* How far the centre of gravity lies inside the convex hull of the supports'
   axes (driven-wheel contacts and caster swivel axes): the least distance
   from the lines through two of them that have all of them on their left
   (the hull's edges); negative outside, -inf for a degenerate hull. */
static double cog_inside(const PlantParams *p) {
    double x[2 + N_CASTERS], y[2 + N_CASTERS];
    x[0] = 0.0; y[0] = 0.5 * p->gauge;
    x[1] = 0.0; y[1] = -0.5 * p->gauge;
    for (int i = 0; i < N_CASTERS; i++) { x[2 + i] = p->caster_x[i]; y[2 + i] = p->caster_y[i]; }
    const int n = 2 + N_CASTERS;
    double inside = INFINITY;
    int edges = 0;
    for (int a = 0; a < n; a++) {
        for (int b = 0; b < n; b++) {
            if (x[a] == x[b] && y[a] == y[b]) continue;
            bool supporting = true;
            for (int c = 0; c < n && supporting; c++)
                supporting = left_of(x[a], y[a], x[b], y[b], x[c], y[c]) >= -1e-12;
            if (!supporting) continue;
            edges++;
            inside = fmin(inside, left_of(x[a], y[a], x[b], y[b], p->x_G, p->y_G));
        }
    }
    return edges >= 3 ? inside : -INFINITY;
}

/* The rules between parameters, in the words of as_sim.params.PlantParams. */
static bool combinations_hold(const ModelInstance *m, const PlantParams *p) {
    bool ok = true;
    if (!(p->s_adh <= p->s_slide)) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "plant parameters s_adh = %g, s_slide = %g: s_adh must not exceed s_slide (a "
                  "wheel re-adheres below the slip it slides above)", p->s_adh, p->s_slide);
        ok = false;
    }
    if (!(p->v_adh_min <= p->v_slide_min)) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "plant parameters v_adh_min = %g, v_slide_min = %g m/s: v_adh_min must not "
                  "exceed v_slide_min", p->v_adh_min, p->v_slide_min);
        ok = false;
    }
    if (p->compliance && !(p->J_motor < p->J_w)) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "plant parameters J_motor = %g, J_w = %g kg m^2: with compliance = 1 the "
                  "motor's inertia J_motor is the part of J_w on the motor side of the drive "
                  "train and must be less than J_w (the wheel keeps the rest)", p->J_motor,
                  p->J_w);
        ok = false;
    }
    bool axes_clear = true;
    for (int i = 0; i < N_CASTERS; i++) {
        if (!(fabs(p->caster_x[i]) > p->trail)) {
            model_log(m, MODEL_ERROR, "logStatusError",
                      "plant parameter caster_x_%s = %g: the %s swivel axis must lie further "
                      "than the trail %g m from the driven axle", CASTER[i], p->caster_x[i],
                      CASTER[i], p->trail);
            ok = axes_clear = false;
        }
    }
    if (axes_clear && !(cog_inside(p) > p->trail)) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "plant parameters x_G = %g, y_G = %g m: the centre of gravity must lie inside "
                  "the support polygon of the driven wheels and caster axes, more than the "
                  "trail %g m from its edges; outside, a support would have to pull (a "
                  "negative normal force)", p->x_G, p->y_G, p->trail);
        ok = false;
    }
    return ok;
}

ModelStatus model_exit_initialization(ModelInstance *m) {
    ModelData *d = &m->data;
    if (!ranges_hold(m)) return MODEL_ERROR;
    plant_params_from(d, &d->p);
    if (!combinations_hold(m, &d->p)) return MODEL_ERROR;
    const int status = plant_run_init(&d->run, &d->p, d->r[VR_sigma_rel], d->r[VR_tau_xi],
                                      d->r[VR_tau_I], (uint64_t)d->i[IVR_seed],
                                      d->r[VR_caster_angle]);
    if (status != PLANT_OK) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "the normal forces have no solution: the centre of gravity x_G = %g, y_G = "
                  "%g m is outside the polygon of the supports", d->p.x_G, d->p.y_G);
        return MODEL_ERROR;
    }
    d->started = true;
    return MODEL_OK;
}

/* ---------------------------------------------------------------- outputs */

/* The state after the last step as outputs; they depend on no input. */
void model_calculate_values(ModelInstance *m) {
    ModelData *d = &m->data;
    if (!d->started) return; /* before initialisation: nothing computed yet */
    const PlantParams *p = &d->p;
    const PlantState *s = &d->run.state;
    double *r = d->r;
    double left, right; /* the motor encoders, as as_sim.engine_sim reports them */
    plant_motor_speeds(p, s, &left, &right);
    r[VR_n_L] = left * p->N_g * RPM_PER_RAD_S;
    r[VR_n_R] = right * p->N_g * RPM_PER_RAD_S;
    r[VR_I_L] = s->I[0];
    r[VR_I_R] = s->I[1];
    r[VR_I_rep_L] = d->run.I_rep[0];
    r[VR_I_rep_R] = d->run.I_rep[1];
    r[VR_T_L] = s->T[0];
    r[VR_T_R] = s->T[1];
    plant_measured_motion(p, s, &r[VR_v_meas], &r[VR_w_meas]);
    r[VR_X] = s->X;
    r[VR_Y] = s->Y;
    r[VR_theta] = s->theta;
    r[VR_v] = s->u;
    r[VR_v_y] = s->v_y;
    r[VR_w] = s->omega;
    const int phi[N_CASTERS] = {VR_phi_LF, VR_phi_RF, VR_phi_LB, VR_phi_RB};
    const int bore[N_CASTERS] = {VR_T_bore_LF, VR_T_bore_RF, VR_T_bore_LB, VR_T_bore_RB};
    const int mode[N_CASTERS] = {IVR_mode_LF, IVR_mode_RF, IVR_mode_LB, IVR_mode_RB};
    double bore_sum = 0.0;
    for (int i = 0; i < N_CASTERS; i++) {
        r[phi[i]] = s->phi[i];
        r[bore[i]] = s->T_bore[i];
        d->i[mode[i]] = s->mode[i];
        bore_sum += s->T_bore[i];
    }
    r[VR_T_bore_sum] = bore_sum;
    const int normal[N_SUPPORTS] = {VR_F_N_L, VR_F_N_R, VR_F_N_LF, VR_F_N_RF, VR_F_N_LB,
                                    VR_F_N_RB};
    for (int j = 0; j < N_SUPPORTS; j++) r[normal[j]] = s->F_N[j];
}

/* ------------------------------------------------------------------ steps */

ModelStatus model_do_step(ModelInstance *m, double h) {
    ModelData *d = &m->data;
    const double h_plant = d->p.h;
    const double n = nearbyint(h / h_plant);
    if (fabs(n * h_plant - h) > STEP_TOLERANCE * fmax(h, h_plant)) {
        model_log(m, MODEL_ERROR, "logStatusError",
                  "communication step %.17g s is not a whole number of plant steps h = %g s "
                  "(the command is held for whole steps)", h, h_plant);
        return MODEL_ERROR;
    }
    const double v = d->r[VR_v_cmd], w = d->r[VR_w_cmd];
    for (double k = 0.0; k < n; k += 1.0) {
        const int status = plant_run_step(&d->p, &d->run, PLANT_VELOCITY, v, w);
        if (status == PLANT_BAD_COMMAND) {
            model_log(m, MODEL_ERROR, "logStatusError",
                      "plant step at t = %g s refused the non-finite command (%g, %g)",
                      d->run.state.t, v, w);
            return MODEL_ERROR;
        }
        if (status == PLANT_TIPS) {
            model_log(m, MODEL_ERROR, "logStatusError",
                      "plant step at t = %g s: the vehicle tips over: the acceleration (a_x, "
                      "a_y) = (%.3g, %.3g) m/s^2 at the CoG height z_G = %g m moves the "
                      "effective centre of gravity outside the supports (load_transfer = 1)",
                      d->run.state.t, d->run.state.a_G[0], d->run.state.a_G[1], d->p.z_G);
            return MODEL_ERROR;
        }
        if (status != PLANT_OK) {
            model_log(m, MODEL_ERROR, "logStatusError",
                      "plant step at t = %g s refused: the normal forces have no solution (the "
                      "centre of gravity x_G = %g, y_G = %g m is outside the supports)",
                      d->run.state.t, d->p.x_G, d->p.y_G);
            return MODEL_ERROR;
        }
    }
    return MODEL_OK;
}
