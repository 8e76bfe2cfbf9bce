/* mbd-run/cmd_animate.c — `mbd-run animate`: one self-contained HTML file
 * (inline JavaScript on a canvas, no network, no other files) that plays the
 * simulated walk (the paper's wse_ani.m).  The walker is drawn from the
 * model's geometry (m->tape_draw): every body a line from its origin to its
 * children's origins, its contact centres and its point masses; circular
 * feet as circles; masses as dots sized by mass; the slope line.  Frames are
 * sampled at 60 per simulated second, interpolated linearly between the
 * recorded samples, and embedded as a JSON array. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"
#include "mbd-run/plot.h"
#include "mbd-run/record.h"

#define FPS 60
/* at most this many frames (10 minutes at 60 per second): a longer walk is
 * played from fewer frames per simulated second (the player reads M.fps) */
#define MAX_FRAMES 36000

/* frames per simulated second and the number of frames for the recorded
 * time span */
static double frame_rate(const plot_trace *tr, int *nf)
{
  double span = tr->rows[(size_t)(tr->n - 1) * tr->ncol] - tr->rows[0], fps = FPS;
  if (span * FPS + 1 > MAX_FRAMES) fps = (MAX_FRAMES - 1) / span;
  *nf = (int)floor(span * fps + 1e-9) + 1;
  if (*nf > MAX_FRAMES) *nf = MAX_FRAMES;
  return fps;
}

static const char page_head[] =
    "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    "<meta name=\"viewport\" content=\"width=device-width\">\n";

static const char page_style[] =
    "<style>\n"
    "body{margin:0;font:14px sans-serif;background:#fff;color:#222}\n"
    "#view{display:block;width:100%;max-width:800px;background:#f8fbff}\n"
    "#ctl{padding:6px;max-width:800px;display:flex;gap:8px;align-items:center}\n"
    "#slider{flex:1}\n"
    "#status{font-size:11px;color:#888;padding:0 6px}\n"
    "</style>\n";

static const char page_body[] =
    "<canvas id=\"view\" width=\"800\" height=\"480\"></canvas>\n"
    "<div id=\"ctl\"><button id=\"play\" type=\"button\">pause</button>\n"
    "<label>speed <select id=\"speed\"><option value=\"0.1\">0.1x</option>"
    "<option value=\"0.25\">0.25x</option><option value=\"0.5\">0.5x</option>"
    "<option value=\"1\" selected>1x</option><option value=\"2\">2x</option></select></label>\n"
    "<input id=\"slider\" type=\"range\" min=\"0\" max=\"1\" step=\"1\" value=\"0\">\n"
    "<span id=\"time\">t = 0.000 s</span></div>\n"
    "<div id=\"status\" data-state=\"loading\">loading</div>\n";

/* the player; MODEL and FRAMES are defined before it */
static const char page_script[] =
    "<script>\n"
    "(function(){\n"
    "'use strict';\n"
    "var M = MODEL, F = FRAMES, NF = F.length;\n"
    "var cv = document.getElementById('view'), cx = cv.getContext('2d');\n"
    "var play = document.getElementById('play'), speed = document.getElementById('speed');\n"
    "var slider = document.getElementById('slider'), tlab = document.getElementById('time');\n"
    "var status = document.getElementById('status');\n"
    "var NB = M.bodies.length, NCT = M.contacts.length, NM = M.masses.length;\n"
    "var ACT = 1, DRAW = 2;\n"
    "function bx(f, b){ return f[DRAW + 3*b]; }\n"
    "function by(f, b){ return f[DRAW + 3*b + 1]; }\n"
    "function ccx(f, c){ return f[DRAW + M.dc + 3*c]; }\n"
    "function ccy(f, c){ return f[DRAW + M.dc + 3*c + 1]; }\n"
    "function ccr(f, c){ return f[DRAW + M.dc + 3*c + 2]; }\n"
    "function mx(f, k){ return f[DRAW + M.dm + 2*k]; }\n"
    "function my(f, k){ return f[DRAW + M.dm + 2*k + 1]; }\n"
    "/* extents in the slope frame */\n"
    "var X0 = Infinity, X1 = -Infinity, Y0 = 0, Y1 = -Infinity, FW = 0;\n"
    "function pts(f, cb){ var i;\n"
    "  for (i = 0; i < NB; i++) cb(bx(f,i), by(f,i));\n"
    "  for (i = 0; i < NCT; i++) { var r = ccr(f,i); cb(ccx(f,i)-r, ccy(f,i)-r); cb(ccx(f,i)+r, ccy(f,i)+r); }\n"
    "  for (i = 0; i < NM; i++) cb(mx(f,i), my(f,i)); }\n"
    "F.forEach(function(f){ var a = Infinity, b = -Infinity;\n"
    "  pts(f, function(x, y){ if (!isFinite(x) || !isFinite(y)) return;\n"
    "    a = Math.min(a, x); b = Math.max(b, x); X0 = Math.min(X0, x); X1 = Math.max(X1, x);\n"
    "    Y0 = Math.min(Y0, y); Y1 = Math.max(Y1, y); });\n"
    "  FW = Math.max(FW, b - a); });\n"
    "if (!isFinite(X0)) { X0 = -1; X1 = 1; Y1 = 1; }\n"
    "var asp = cv.width / cv.height;\n"
    "var H = Math.max((Y1 - Y0) * 1.6, 1e-6), W = Math.max((X1 - X0) * 1.15, FW * 1.6, H * asp);\n"
    "var follow = false;\n"
    "if (W > 2.5 * H * asp) { follow = true; W = 2.5 * H * asp; }\n"
    "H = W / asp;\n"
    "var S = cv.width / W, CY = (Y0 + Y1) / 2, CX0 = (X0 + X1) / 2;\n"
    "var mmax = 0; M.masses.forEach(function(q){ mmax = Math.max(mmax, q.m); });\n"
    "var cols = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b'];\n"
    "function draw(fi){\n"
    "  var f = F[fi], i, c;\n"
    "  cx.setTransform(1, 0, 0, 1, 0, 0);\n"
    "  cx.fillStyle = '#f8fbff'; cx.fillRect(0, 0, cv.width, cv.height);\n"
    "  var camx = follow ? bx(f, 0) : CX0;\n"
    "  cx.translate(cv.width / 2, cv.height / 2); cx.scale(S, -S); cx.rotate(-M.slope);\n"
    "  cx.translate(-camx, -CY);\n"
    "  var px = 1 / S;\n"
    "  /* the ground: y = 0 of the slope frame */\n"
    "  cx.fillStyle = '#d9d4c7'; cx.fillRect(camx - 2*W, -2*H, 4*W, 2*H);\n"
    "  cx.strokeStyle = '#6b5f45'; cx.lineWidth = 2*px;\n"
    "  cx.beginPath(); cx.moveTo(camx - 2*W, 0); cx.lineTo(camx + 2*W, 0); cx.stroke();\n"
    "  /* footholds of the heel strikes so far */\n"
    "  cx.lineCap = 'round'; cx.lineJoin = 'round';\n"
    "  /* bodies: origin to children, contact centres, masses */\n"
    "  for (i = 0; i < NB; i++) {\n"
    "    cx.strokeStyle = cols[i % cols.length]; cx.lineWidth = 3*px; cx.beginPath();\n"
    "    var ox = bx(f, i), oy = by(f, i);\n"
    "    M.bodies.forEach(function(b, j){ if (b.parent === i) { cx.moveTo(ox, oy); cx.lineTo(bx(f,j), by(f,j)); } });\n"
    "    for (c = 0; c < NCT; c++) if (M.contacts[c].body === i && M.contacts[c].circle) {\n"
    "      cx.moveTo(ox, oy); cx.lineTo(ccx(f,c), ccy(f,c)); }\n"
    "    for (c = 0; c < NM; c++) if (M.masses[c].body === i) { cx.moveTo(ox, oy); cx.lineTo(mx(f,c), my(f,c)); }\n"
    "    cx.stroke();\n"
    "  }\n"
    "  /* feet: circles (stance feet filled), point feet as small discs */\n"
    "  for (c = 0; c < NCT; c++) {\n"
    "    if (!M.contacts[c].circle) continue;\n"
    "    var on = (f[ACT] >> c) & 1, r = ccr(f, c);\n"
    "    cx.strokeStyle = cols[M.contacts[c].body % cols.length]; cx.lineWidth = 2*px;\n"
    "    cx.beginPath(); cx.arc(ccx(f,c), ccy(f,c), Math.max(r, 3*px), 0, 2*Math.PI);\n"
    "    if (on) { cx.fillStyle = 'rgba(0,0,0,0.18)'; cx.fill(); }\n"
    "    cx.stroke();\n"
    "  }\n"
    "  /* point masses: dots sized by mass */\n"
    "  cx.fillStyle = '#222';\n"
    "  for (c = 0; c < NM; c++) {\n"
    "    var rr = (2.5 + 6 * Math.sqrt(mmax > 0 ? M.masses[c].m / mmax : 1)) * px;\n"
    "    cx.beginPath(); cx.arc(mx(f,c), my(f,c), rr, 0, 2*Math.PI); cx.fill();\n"
    "  }\n"
    "  cx.setTransform(1, 0, 0, 1, 0, 0);\n"
    "  var st = 0; M.steps.forEach(function(t){ if (t <= f[0] + 1e-12) st++; });\n"
    "  cx.fillStyle = '#222'; cx.font = '14px sans-serif';\n"
    "  cx.fillText(M.name + '   t = ' + f[0].toFixed(3) + ' s   step ' + st + ' of ' + M.steps.length, 10, 20);\n"
    "  tlab.textContent = 't = ' + f[0].toFixed(3) + ' s';\n"
    "  slider.value = fi;\n"
    "}\n"
    "var T1 = F[NF - 1][0], T0 = F[0][0];\n"
    "function frameAt(t){ var k = Math.round((t - T0) * M.fps); return Math.max(0, Math.min(NF - 1, k)); }\n"
    "var now = T0, running = true, last = null;\n"
    "slider.max = NF - 1;\n"
    "var m = /(?:^#|&)t=([0-9.eE+-]+)/.exec(location.hash);\n"
    "if (m) { now = Math.max(T0, Math.min(T1, parseFloat(m[1]))); running = false; }\n"
    "play.textContent = running ? 'pause' : 'play';\n"
    "play.onclick = function(){ running = !running; last = null; if (running && now >= T1) now = T0;\n"
    "  play.textContent = running ? 'pause' : 'play'; };\n"
    "slider.oninput = function(){ now = T0 + slider.value / M.fps; draw(frameAt(now)); };\n"
    "function tick(ts){\n"
    "  if (running) {\n"
    "    if (last !== null) now += (ts - last) / 1000 * parseFloat(speed.value);\n"
    "    last = ts;\n"
    "    if (now > T1) now = T0;\n"
    "    draw(frameAt(now));\n"
    "  } else last = null;\n"
    "  requestAnimationFrame(tick);\n"
    "}\n"
    "draw(frameAt(now));\n"
    "status.setAttribute('data-state', 'ready'); status.textContent = 'ready: ' + NF + ' frames';\n"
    "requestAnimationFrame(tick);\n"
    "})();\n"
    "</script>\n";

/* every string inside the <script>: a name cannot close the script element
 * (json_str_script escapes <, >, & and U+2028/2029) */
static void json_name(FILE *f, const char *s) { json_str_script(f, s); }

static int write_page(FILE *f, const mbd_model *m, const plot_trace *tr, double slope, const char *slope_name,
                      const cli_record *rec, const char *output)
{
  const int nc = tr->ncol;
  fputs(page_head, f);
  /* the run's record: a JSON block no browser runs (json_str_script: no
   * "</script>" in it) */
  fputs("<script type=\"application/json\" id=\"mbd-run-record\">{", f);
  cli_record_json(f, rec, output, 1);
  fputs("}</script>\n", f);
  fputs("<title>mbd-run animate: ", f);
  for (const char *p = m->name; *p; p++) {
    if (*p == '<') fputs("&lt;", f);
    else if (*p == '&') fputs("&amp;", f);
    else fputc(*p, f);
  }
  fputs("</title>\n", f);
  /* errors land in the title and the status line (the headless test reads them) */
  fputs("<script>window.onerror = function(msg, src, line){ document.title = 'JS-ERROR: ' + msg;"
        " var s = document.getElementById('status'); if (s) { s.setAttribute('data-state', 'error');"
        " s.textContent = 'JS-ERROR: ' + msg + ' (line ' + line + ')'; } };</script>\n",
        f);
  fputs(page_style, f);
  fputs("</head>\n<body>\n", f);
  fputs(page_body, f);
  fputs("<script>\nvar MODEL = {\"name\": ", f);
  json_name(f, m->name);
  int nf;
  double fps = frame_rate(tr, &nf);
  fputs(", \"fps\": ", f);
  json_num(f, fps);
  fputs(", \"slope\": ", f);
  json_num(f, slope);
  fputs(", \"slope_param\": ", f);
  if (slope_name) json_name(f, slope_name);
  else fputs("null", f);
  fprintf(f, ", \"dc\": %d, \"dm\": %d,\n\"bodies\": [", m->draw_contacts, m->draw_masses);
  for (int b = 0; b < m->nbody; b++) {
    fprintf(f, "%s{\"name\": ", b ? ", " : "");
    json_name(f, m->bodies[b].name);
    fprintf(f, ", \"parent\": %d}", m->bodies[b].parent);
  }
  fputs("],\n\"contacts\": [", f);
  for (int c = 0; c < m->nc; c++) {
    fprintf(f, "%s{\"name\": ", c ? ", " : "");
    json_name(f, m->contacts[c].name);
    fprintf(f, ", \"body\": %d, \"circle\": %s}", m->contacts[c].body,
            m->contacts[c].kind == MBD_CONTACT_CIRCLE ? "true" : "false");
  }
  fputs("],\n\"masses\": [", f);
  for (int k = 0; k < m->n_masses; k++) {
    fprintf(f, "%s{\"body\": %d, \"m\": ", k ? ", " : "", m->mass_body[k]);
    json_num(f, m->mass_value[k]);
    fputs("}", f);
  }
  fputs("],\n\"steps\": [", f);
  int first = 1;
  for (int i = 0; i < tr->nev; i++)
    if (tr->ev[i].is_step) {
      fprintf(f, "%s%.6f", first ? "" : ", ", tr->ev[i].t);
      first = 0;
    }
  fputs("]};\n", f);
  /* frames: [t, active bits, draw outputs...] at FPS per simulated second */
  fputs("var FRAMES = [\n", f);
  double t0 = tr->rows[0], t1 = tr->rows[(size_t)(tr->n - 1) * nc];
  int j = 0;
  for (int k = 0; k < nf; k++) {
    double t = t0 + (double)k / fps;
    if (k == nf - 1 && t > t1) t = t1;
    while (j + 1 < tr->n && tr->rows[(size_t)(j + 1) * nc] <= t) j++;
    const double *a = tr->rows + (size_t)j * nc, *b = j + 1 < tr->n ? a + nc : a;
    double s = b[0] > a[0] ? (t - a[0]) / (b[0] - a[0]) : 0.0;
    if (s < 0) s = 0;
    if (s > 1) s = 1;
    unsigned bits = 0;
    for (int c = 0; c < m->nc && c < 31; c++)
      if (a[tr->col_act + c] != 0) bits |= 1u << c;
    fprintf(f, "[%.4f,%u", t, bits);
    for (int i = 0; i < m->n_draw; i++) {
      double v = a[tr->col_draw + i] + s * (b[tr->col_draw + i] - a[tr->col_draw + i]);
      if (isfinite(v)) fprintf(f, ",%.5f", fabs(v) < 5e-6 ? 0.0 : v);
      else fputs(",null", f);
    }
    fputs(k + 1 < nf ? "],\n" : "]\n", f);
  }
  fputs("];\n</script>\n", f);
  fputs(page_script, f);
  fputs("</body>\n</html>\n", f);
  return ferror(f) ? -1 : 0;
}

int cmd_animate(int argc, char **argv)
{
  cli_opts o;
  int load_rc;
  plot_cli pc;
  mbd_model *m = NULL;
  plot_trace tr = {0};
  mbd_sim_result res;
  cli_file cf = {0};
  int *slide = NULL, rc = 1, open = 0;
  char slope_name[128];
  cli_record rec;
  cli_record_init(&rec, "animate");
  argc = plot_cli_extract(argc, argv, "animate", &pc);
  if (argc < 0) return 2;
  if (pc.format) {
    cli_error("animate: unknown option '--format' (the output is one HTML file)");
    return 2;
  }
  if (cli_parse(argc, argv, "animate", "set method dt tol steps tmax out guess jacobian map-steps max-iter", &o))
    return 2;
  if (o.steps < 0) o.steps = 4;
  const char *out = o.out ? o.out : "walk.html";
  if (cli_file_check(out)) return 1;   /* before the work */
  if (!(m = cli_load_status(&o, &load_rc))) return load_rc;
  if (cli_record_opts(&rec, "animate", m, &o, pc.fixedpoint)) goto done;
  cli_record_add(&rec, "start", "%s", pc.fixedpoint ? "fixedpoint" : "initial");
  if (!(slide = calloc((size_t)m->nq + 1, sizeof *slide))) goto done;
  plot_joint_types(cli_model_path(&o), m, slide, slope_name, sizeof slope_name);
  /* the view is rotated by the slope: --slope-param NAME, else the
   * parameter the model's <world slope> names, else "gamma" if present;
   * --slope-param none: no rotation */
  const char *sp = pc.slope_param ? pc.slope_param : slope_name[0] ? slope_name : "gamma";
  double slope = 0.0;
  cli_record_add(&rec, "slope_param", "%s", sp);
  int ip = strcmp(sp, "none") == 0 ? -1 : mbd_model_find_p(m, sp);
  if (pc.slope_param && strcmp(sp, "none") != 0 && ip < 0) {
    cli_error("animate: --slope-param %s: %s has no parameter of that name", sp, m->file);
    rc = 2;
    goto done;
  }
  if (plot_trace_run(&o, &pc, m, &tr, &res, "animate: simulating")) goto done;
  if (tr.n < 1) {
    cli_error("animate: nothing was recorded");
    goto done;
  }
  if (ip >= 0) {
    /* the value in force: the model default, or a --set override (compiled in) */
    slope = m->p_default[ip];
  }
  if (cli_file_open(&cf, out)) goto done;
  open = 1;
  char oname[256];
  cli_record_output(out, oname, sizeof oname);
  if (write_page(cf.f, m, &tr, slope, ip >= 0 ? m->p_names[ip] : NULL, &rec, oname)) {
    cli_error("%s: write error", out);
    goto done;
  }
  open = 0;
  if (cli_file_commit(&cf)) goto done;
  const char *outcome = mbd_outcome_name(res.outcome);
  if (res.outcome == MBD_OUT_FAIL && res.fail >= 0) outcome = m->fail_names[res.fail];
  int nf;
  double fps = frame_rate(&tr, &nf);
  printf("%s: %s at t = %.6f s after %d steps; %d frames written to %s\n", m->name, outcome, res.t,
         res.steps, nf, out);
  plot_trace_note(&tr);
  if (fps < FPS) printf("(at most %d frames: %.4g per simulated second instead of %d)\n", MAX_FRAMES, fps, FPS);
  rc = res.outcome == MBD_OUT_COMPLETED ? 0 : 3;   /* a fall is written and exits 3, as simulate */
done:
  cli_record_free(&rec);
  if (open) cli_file_abort(&cf);
  free(slide);
  plot_trace_free(&tr);
  mbd_model_free(m);
  return rc;
}
