/* mbd-run/cmd_info.c — `mbd-run info`: what the model is and what was
 * generated from it, and the complete (dependent) initial state. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"

static const char *kind_name(const mbd_contact *c)
{
  switch (c->kind) {
  case MBD_CONTACT_CIRCLE: return "rolling circle";
  case MBD_CONTACT_DISC: return "rolling disc";
  case MBD_CONTACT_SPHERE: return "rolling sphere";
  case MBD_CONTACT_POINT: return "point foot";
  default: return "joint stop";
  }
}

int cmd_info(int argc, char **argv)
{
  cli_opts o;
  int load_rc;
  mbd_model *m;
  mbd_data *d;
  mbd_err err;
  char nb[160];
  if (cli_parse(argc, argv, "info", "set", &o)) return 2;
  if (!(m = cli_load_status(&o, &load_rc))) return load_rc;
  if (!(d = mbd_data_alloc(m, &err))) {
    cli_error("%s", err.msg);
    mbd_model_free(m);
    return 1;
  }
  printf("model %s (%s)\n", m->name, m->file);
  if (m->dim == 3)
    printf("spatial model (<world dim=\"3\">); plots show the sagittal (x-y) projection, the lateral motion and a "
           "view from above (x-z); animate a rotatable 3D view\n");
  printf("\nparameters (%d):\n", m->np);
  for (int i = 0; i < m->np; i++)
    printf("  %-10s = %-12.6g %-8s %s\n", m->p_names[i], m->p_default[i],
           m->p_units[i] ? m->p_units[i] : "", m->p_desc[i] ? m->p_desc[i] : "");
  printf("\nbodies (%d):\n", m->nbody);
  for (int i = 0; i < m->nbody; i++)
    printf("  %-10s parent %-10s %s\n", m->bodies[i].name,
           m->bodies[i].parent >= 0 ? m->bodies[i].name == NULL ? "?" : m->bodies[m->bodies[i].parent].name : "(world)",
           m->bodies[i].has_inertia ? "rigid body" : (m->bodies[i].n_masses ? "point masses" : "massless frame"));
  printf("\ngeneralized coordinates (%d):", m->nq);
  for (int i = 0; i < m->nq; i++) printf(" %s", m->q_names[i]);
  {
    int nc = 0;
    for (int i = 0; i < m->nq; i++) nc += m->q_cyclic[i];
    if (nc) {
      printf("\n  cyclic (the motion does not depend on them):");
      for (int i = 0; i < m->nq; i++)
        if (m->q_cyclic[i]) printf(" %s", m->q_names[i]);
    }
  }
  printf("\n\nunilateral constraints (%d):\n", m->nc);
  for (int i = 0; i < m->nc; i++) {
    const mbd_contact *c = &m->contacts[i];
    char how[160];
    /* a latch (liftoff="hold") holds both ways once struck: it is not
     * released by a tensile force */
    if (c->liftoff == MBD_LIFTOFF_HOLD && c->release_with >= 0)
      snprintf(how, sizeof how, "latch, opens when %s lifts off", m->contacts[c->release_with].name);
    else if (c->liftoff == MBD_LIFTOFF_HOLD) snprintf(how, sizeof how, "latch, never opens");
    else snprintf(how, sizeof how, "lift-off %s", c->liftoff == MBD_LIFTOFF_FAIL ? "fails the run" : "releases");
    int vel = c->ncomp > 1 && m->comp_velocity[c->comp0 + 1];
    printf("  %-10s %-15s on %-8s %d equation%s, %s%s%s\n", c->name, kind_name(c),
           m->bodies[c->body].name, c->ncomp,
           c->kind == MBD_CONTACT_POINT ? "s (gap, pinned in x and z)"
           : c->ncomp > 1 ? (vel ? "s (gap, rolling on the velocities)" : "s (gap, rolling)") : " (gap)", how,
           c->guard >= 0 ? ", guarded" : "", c->slide ? ", slides over mu (Coulomb)" : "");
  }
  if (m->n_fails) {
    printf("\nfail conditions:");
    for (int i = 0; i < m->n_fails; i++) printf(" %s", m->fail_names[i]);
    printf("\n");
  }
  if (m->section.present) {
    printf("\nPoincare section: just after the impact of %s; independent:",
           m->contacts[m->section.after].name);
    for (int i = 0; i < m->section.n_indep; i++)
      printf(" %s", mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb));
    printf("\n  relabelling:");
    int any = 0;
    for (int i = 0; i < m->nq; i++)
      if (m->section.swap_q[i] > i) { printf(" %s<->%s", m->q_names[i], m->q_names[m->section.swap_q[i]]); any = 1; }
    for (int i = 0; i < m->nc; i++)
      if (m->section.swap_c[i] > i) { printf(" %s<->%s", m->contacts[i].name, m->contacts[m->section.swap_c[i]].name); any = 1; }
    printf("%s\n", any ? "" : " none");
    if (m->section.n_negate > 0) {
      printf("  mirror (negated after the swaps, with their rates and the lateral anchors):");
      for (int i = 0; i < m->nq; i++)
        if (m->section.neg_q[i]) printf(" %s", m->q_names[i]);
      printf("\n");
    }
  }
  printf("\ngenerated equations (TMT): %d mass coordinates x(q); M̄ %dx%d with %d stored entries\n",
         m->nx, m->nq, m->nq, m->mbar_nnz);
  printf("  expression nodes: %.0f as trees, %zu shared (DAG), %zu in the graph\n", m->nodes_tree,
         m->nodes_dag, m->graph_nodes);
  printf("  dynamics tape: %zu instructions, %zu work slots; linear algebra: %s\n",
         m->tape_dyn_instr, mbd_tape_work_size(m->tape_dyn), mbd_la_name(mbd_la_backend(d->la)));
  if (m->mass_singular)
    printf("  M̄ is singular ('%s' has no inertia): solved as M̄ + s DᵀD over the enforced "
           "constraints (dense)\n", m->q_names[m->mass_free]);
  printf("  generation time: %.2f ms\n", 1e3 * m->gen_seconds);

  if (mbd_initial_state(m, d, &err) != MBD_OK) {
    cli_error("%s", err.msg);
    mbd_data_free(d);
    mbd_model_free(m);
    return 1;
  }
  /* how the section (the initial state's contact state) holds each variable */
  unsigned char *held = calloc(2 * (size_t)m->nq + 1, 1);
  if (!held || mbd_section_roles(m, d, held, &err) != MBD_OK) {
    cli_error("%s", held ? err.msg : "out of memory");
    free(held);
    mbd_data_free(d);
    mbd_model_free(m);
    return 1;
  }
  if (m->section.present) {
    printf("\nthe section holds:");
    for (int i = 0; i < 2 * m->nq; i++)
      if (held[i] == MBD_HELD_INDEP) printf(" %s", mbd_model_state_name(m, i, nb, sizeof nb));
    printf(" independent;");
    for (int i = 0; i < 2 * m->nq; i++)
      if (held[i] == MBD_HELD_CONSTRAINT) printf(" %s", mbd_model_state_name(m, i, nb, sizeof nb));
    printf(" solved from the constraints (active");
    for (int c = 0; c < m->nc; c++) if (m->init_active[c]) printf(" %s", m->contacts[c].name);
    printf("; touching");
    int any = 0;
    for (int c = 0; c < m->nc; c++)
      if (m->init_touching[c] && !m->init_active[c]) { printf(" %s", m->contacts[c].name); any = 1; }
    printf("%s)\n", any ? "" : " none");
    any = 0;
    for (int i = 0; i < m->nq; i++)
      if (held[i] == MBD_HELD_CYCLIC) {
        if (!any) printf("  cyclic (carried from the state completed; the motion does not depend on them):");
        printf(" %s", m->q_names[i]);
        any = 1;
      }
    if (any) printf("\n");
    printf("  not held (taken from <initial> at every section point):");
    any = 0;
    for (int i = 0; i < 2 * m->nq; i++)
      if (held[i] == MBD_HELD_INITIAL) {
        printf(" %s = %g", mbd_model_state_name(m, i, nb, sizeof nb), d->q[i]);
        any = 1;
      }
    printf("%s\n", any ? "" : " none");
  }
  printf("\ninitial state (dependent values computed from the constraints):\n");
  for (int i = 0; i < 2 * m->nq; i++)
    printf("  %-10s = %12.4f   %s\n", mbd_model_state_name(m, i, nb, sizeof nb), d->q[i],
           held[i] == MBD_HELD_CONSTRAINT ? "dependent"
           : !m->section.present ? "given"
           : held[i] == MBD_HELD_INDEP ? "independent"
           : held[i] == MBD_HELD_CYCLIC ? "cyclic (carried by the section)"
           : "not held by the section (from <initial>)");
  free(held);
  printf("  active:");
  /* a rolling contact has a foothold (its anchor on the ground); a stop has none */
  for (int i = 0; i < m->nc; i++) {
    const mbd_contact *mc = &m->contacts[i];
    const double *a = d->anchor + mc->anchor0;
    if (d->active[i] && mc->n_anchor > 0 && m->comp_velocity[mc->comp0 + 1]) {
      if (mc->kind == MBD_CONTACT_CIRCLE)
        printf(" %s (footprint %.4f; rolling on the velocities)", mc->name, a[0]);
      else printf(" %s", mc->name);
    }
    else if (d->active[i] && mc->n_anchor == 2)
      printf(" %s (foothold %.4f %.4f)", mc->name, a[0], a[1]);
    else if (d->active[i] && mc->n_anchor == 1)
      printf(" %s (foothold %.4f)", mc->name, a[0]);
    else if (d->active[i]) printf(" %s", mc->name);
  }
  printf("\n");
  mbd_aux(m, d);
  printf("  energy: kinetic %.6f J, potential %.6f J\n", d->aux[m->aux.kinetic], d->aux[m->aux.potential]);
  mbd_data_free(d);
  mbd_model_free(m);
  return 0;
}
