/* A DITSMPC loop in C (docs/tutorials/embedding_c.md): the controller and the
 * plant come from the JSON documents Python wrote (Controller.to_json(),
 * Plant.to_json()); the reference is computed here. Prints one line per step:
 * t, q1, q2, tau1, tau2.
 *
 *   embedding_c controller.json plant.json STEPS */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "ditsmpc.h"

static char *slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(2); }
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    char *buf = malloc((size_t)n + 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) exit(2);
    fclose(f);
    buf[n] = 0;
    *len = (size_t)n;
    return buf;
}

/* r(t) = [sin t/2, cos t/2, cos(t/2)/2, -sin(t/2)/2] (rad, rad/s). */
static void reference(double t, double r[4]) {
    r[0] = sin(0.5 * t);
    r[1] = cos(0.5 * t);
    r[2] = 0.5 * cos(0.5 * t);
    r[3] = -0.5 * sin(0.5 * t);
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: %s controller.json plant.json STEPS\n", argv[0]);
        return 2;
    }
    size_t len;
    char *text = slurp(argv[1], &len);
    ditsmpc_controller *ctrl = NULL;
    if (ditsmpc_controller_create(text, len, &ctrl) != DITSMPC_STATUS_OK) {
        fprintf(stderr, "controller: %s\n", ditsmpc_controller_last_error(NULL));
        return 1;
    }
    free(text);
    text = slurp(argv[2], &len);
    ditsmpc_plant *plant = NULL;
    if (ditsmpc_plant_create(text, len, &plant) != DITSMPC_STATUS_OK) {
        fprintf(stderr, "plant: %s\n", ditsmpc_plant_last_error(NULL));
        return 1;
    }
    free(text);

    const double ts = 0.01;
    const long steps = atol(argv[3]);
    double s[4], next[4], r[4], r_next[4], tau[2];
    reference(0.0, s);                 /* start on the reference */
    s[0] += 0.05;
    s[1] -= 0.05;
    for (long k = 0; k < steps; k++) {
        reference(k * ts, r);
        reference((k + 1) * ts, r_next);
        int rc = ditsmpc_controller_step(ctrl, s, 4, r, 4, r_next, 4, tau, 2);
        if (rc != DITSMPC_STATUS_OK) {
            fprintf(stderr, "step %ld: %s\n", k,
                    ditsmpc_controller_last_error(ctrl));
            return 1;
        }
        printf("%.17g %.17g %.17g %.17g %.17g\n", k * ts, s[0], s[1], tau[0],
               tau[1]);
        rc = ditsmpc_plant_step(plant, s, 4, tau, 2, ts, 10, next, 4);
        if (rc != DITSMPC_STATUS_OK) {
            fprintf(stderr, "plant: %s\n", ditsmpc_plant_last_error(plant));
            return 1;
        }
        for (int i = 0; i < 4; i++) s[i] = next[i];
    }
    ditsmpc_controller_destroy(ctrl);
    ditsmpc_plant_destroy(plant);
    return 0;
}
