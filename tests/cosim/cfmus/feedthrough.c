/* Feedthrough: every output equals the input of its type (FMI 2: Real, Integer, Boolean,
 * String, Enumeration; FMI 3: every type including Binary). */
#include "model.h"

void model_init(Inst *m) { model_calc(m); }

static void copy(Inst *m, unsigned from, unsigned to) {
    Value *a = &m->v[from], *b = &m->v[to];
    char *s = b->s;
    unsigned char *bin = b->bin;
    if (VARS[from].type == T_STR) {
        if (!s || strcmp(s, a->s ? a->s : "") != 0) {
            free(s);
            s = strdup(a->s ? a->s : "");
        }
    }
    if (VARS[from].type == T_BIN) {
        free(bin);
        bin = malloc(a->nbin ? a->nbin : 1);
        memcpy(bin, a->bin, a->nbin);
    }
    *b = *a;
    b->s = VARS[from].type == T_STR ? s : NULL;
    b->bin = VARS[from].type == T_BIN ? bin : NULL;
}

/* inputs and outputs alternate after time: input vr = 1 + 2k, output vr = 2 + 2k */
void model_calc(Inst *m) {
    for (unsigned vr = 1; vr + 1 < NV && VARS[vr].settable && !VARS[vr + 1].settable; vr += 2) copy(m, vr, vr + 1);
}

void model_indicators(Inst *m, double z[]) { (void)m; (void)z; }

bool model_event(Inst *m, bool time_event, bool state_event) {
    (void)m; (void)time_event; (void)state_event;
    return false;
}
