/* mbd-run/cmd_animate.c — `mbd-run animate`: one self-contained HTML file
 * (inline JavaScript on a canvas, no network, no other files) that plays the
 * simulated walk (the paper's wse_ani.m).  The walker is drawn from the
 * model's geometry (m->tape_draw): every body a line from its origin to its
 * children's origins, its contact centres and its point masses; circular
 * feet as circles; masses as dots sized by mass; the slope line.  Frames are
 * sampled at 60 per simulated second, interpolated linearly between the
 * recorded samples, and embedded as a JSON array.
 *
 * A spatial model (<world dim="3">) is played in a rotatable 3D view
 * instead, from its 3D drawing (m->draw3: body origins and rotations,
 * contact shapes and points, masses): a perspective projection of its own
 * on the same 2D canvas (no WebGL, no library: a few kilobytes), with the
 * slope as a gridded floor, the feet's tracks on it, discs, tori and
 * circles in their planes, spheres, points and masses; drag to orbit, wheel,
 * pinch or buttons to zoom. */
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

/* The players: a common head (the page's elements), the model's drawing
 * (page_draw2 for a planar model, page_draw3 for a spatial one: it defines
 * draw(fi)), the clock (play/pause, #t=, the slider), the 3D camera for a
 * spatial model, and the ticker that plays the frames.  MODEL and FRAMES
 * are defined before the script. */
static const char page_player_head[] =
    "<script>\n"
    "(function(){\n"
    "'use strict';\n"
    "var M = MODEL, F = FRAMES, NF = F.length;\n"
    "var cv = document.getElementById('view'), cx = cv.getContext('2d');\n"
    "var play = document.getElementById('play'), speed = document.getElementById('speed');\n"
    "var slider = document.getElementById('slider'), tlab = document.getElementById('time');\n"
    "var status = document.getElementById('status');\n";

static const char page_clock[] =
    "var T1 = F[NF - 1][0], T0 = F[0][0];\n"
    "function frameAt(t){ var k = Math.round((t - T0) * M.fps); return Math.max(0, Math.min(NF - 1, k)); }\n"
    "var now = T0, running = true, last = null;\n"
    "slider.max = NF - 1;\n"
    "var m = /(?:^#|&)t=([0-9.eE+-]+)/.exec(location.hash);\n"
    "if (m) { now = Math.max(T0, Math.min(T1, parseFloat(m[1]))); running = false; }\n"
    "play.textContent = running ? 'pause' : 'play';\n"
    "play.onclick = function(){ running = !running; last = null; if (running && now >= T1) now = T0;\n"
    "  play.textContent = running ? 'pause' : 'play'; };\n"
    "slider.oninput = function(){ now = T0 + slider.value / M.fps; draw(frameAt(now)); };\n";

static const char page_ticker[] =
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

/* the planar drawing */
static const char page_draw2[] =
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
    "}\n";

/* the 3D drawing (spatial models): a perspective projection of its own on
 * the canvas */
static const char page_draw3[] =
    "/* the 3D view's own controls: the canvas takes the pointer (orbit, pinch),\n"
    " * zoom and view buttons after the time */\n"
    "cv.style.touchAction = 'none'; cv.style.cursor = 'move';\n"
    "function button(id, text, title){ var b = document.createElement('button');\n"
    "  b.id = id; b.type = 'button'; b.textContent = text; b.title = title;\n"
    "  document.getElementById('ctl').appendChild(b); return b; }\n"
    "var zin = button('zoomin', '+', 'zoom in'), zout = button('zoomout', '\\u2212', 'zoom out');\n"
    "var home = button('home', 'view', 'the first view');\n"
    "var NB = M.bodies.length, NCT = M.contacts.length, NM = M.masses.length;\n"
    "/* a frame: [t, active bits, per body origin and R (12), per contact\n"
    " * centre, axis, radius, tube, point (11), per mass position (3)] */\n"
    "var ACT = 1, OB = 2, OC = OB + 12*NB, OM = OC + 11*NCT;\n"
    "function fin(x){ return typeof x === 'number' && isFinite(x); }\n"
    "function v3(f, i){ return [f[i], f[i+1], f[i+2]]; }\n"
    "function borg(f, b){ return v3(f, OB + 12*b); }\n"
    "function ccen(f, c){ return v3(f, OC + 11*c); }\n"
    "function caxis(f, c){ return v3(f, OC + 11*c + 3); }\n"
    "function crad(f, c){ return f[OC + 11*c + 6]; }\n"
    "function ctube(f, c){ return f[OC + 11*c + 7]; }\n"
    "function cpt(f, c){ return v3(f, OC + 11*c + 8); }\n"
    "function mpos(f, k){ return v3(f, OM + 3*k); }\n"
    "function add(a, b){ return [a[0]+b[0], a[1]+b[1], a[2]+b[2]]; }\n"
    "function sub(a, b){ return [a[0]-b[0], a[1]-b[1], a[2]-b[2]]; }\n"
    "function mul(a, s){ return [a[0]*s, a[1]*s, a[2]*s]; }\n"
    "function dot(a, b){ return a[0]*b[0] + a[1]*b[1] + a[2]*b[2]; }\n"
    "function cross(a, b){ return [a[1]*b[2]-a[2]*b[1], a[2]*b[0]-a[0]*b[2], a[0]*b[1]-a[1]*b[0]]; }\n"
    "function unit(a){ var n = Math.sqrt(dot(a, a)); return n > 0 ? mul(a, 1/n) : null; }\n"
    "function ok(p){ return fin(p[0]) && fin(p[1]) && fin(p[2]); }\n"
    "/* extents in the slope frame: over the whole walk, and the largest size\n"
    " * of the model in one frame */\n"
    "var X0 = Infinity, X1 = -Infinity, Y0 = 0, Y1 = -Infinity, Z0 = Infinity, Z1 = -Infinity, LS = 0;\n"
    "function pts(f, cb){ var i;\n"
    "  for (i = 0; i < NB; i++) cb(borg(f, i));\n"
    "  for (i = 0; i < NCT; i++) { if (!M.contacts[i].foot) continue;\n"
    "    var c = ccen(f, i), r = crad(f, i) + ctube(f, i);\n"
    "    cb(cpt(f, i)); cb(add(c, [r, r, r])); cb(sub(c, [r, r, r])); }\n"
    "  for (i = 0; i < NM; i++) cb(mpos(f, i)); }\n"
    "F.forEach(function(f){ var a = [Infinity, Infinity, Infinity], b = [-Infinity, -Infinity, -Infinity];\n"
    "  pts(f, function(p){ if (!ok(p)) return;\n"
    "    for (var k = 0; k < 3; k++) { a[k] = Math.min(a[k], p[k]); b[k] = Math.max(b[k], p[k]); }\n"
    "    X0 = Math.min(X0, p[0]); X1 = Math.max(X1, p[0]); Y0 = Math.min(Y0, p[1]); Y1 = Math.max(Y1, p[1]);\n"
    "    Z0 = Math.min(Z0, p[2]); Z1 = Math.max(Z1, p[2]); });\n"
    "  if (isFinite(a[0])) LS = Math.max(LS, Math.sqrt(dot(sub(b, a), sub(b, a)))); });\n"
    "if (!isFinite(X0)) { X0 = Z0 = -1; X1 = Z1 = Y1 = 1; }\n"
    "var SPAN = Math.sqrt((X1-X0)*(X1-X0) + (Y1-Y0)*(Y1-Y0) + (Z1-Z0)*(Z1-Z0));\n"
    "if (!(LS > 0)) LS = SPAN > 0 ? SPAN : 1;\n"
    "/* a walk much longer than the walker: the camera follows it */\n"
    "var follow = Math.sqrt((X1-X0)*(X1-X0) + (Z1-Z0)*(Z1-Z0)) > 2.5 * LS;\n"
    "var S = follow ? LS : Math.max(SPAN, LS);\n"
    "var FOV = 40 * Math.PI / 180, FL = cv.height / 2 / Math.tan(FOV / 2);\n"
    "var D0 = 1.5 * S / (2 * Math.tan(FOV / 2)), AZ0 = 0.6, EL0 = 0.35;\n"
    "var cam = {az: AZ0, el: EL0, d: D0};\n"
    "/* the floor's grid: a round spacing near S/5 */\n"
    "var G = Math.pow(10, Math.floor(Math.log(S / 5) / Math.LN10)), NG = 10;\n"
    "if (G * 5 < S / 5) G *= 5; else if (G * 2 < S / 5) G *= 2;\n"
    "var CY = (Y0 + Y1) / 2;\n"
    "/* the view: the slope frame turned by the slope about z (y up) */\n"
    "var cs = Math.cos(M.slope), sn = Math.sin(M.slope);\n"
    "function world(p){ return [cs*p[0] + sn*p[1], -sn*p[0] + cs*p[1], p[2]]; }\n"
    "var E, ER, EU, EF, NEAR;\n"
    "function look(T){ var ce = Math.cos(cam.el);\n"
    "  E = add(T, mul([ce * Math.sin(cam.az), Math.sin(cam.el), ce * Math.cos(cam.az)], cam.d));\n"
    "  EF = unit(sub(T, E)); ER = unit(cross(EF, [0, 1, 0])) || [1, 0, 0]; EU = cross(ER, EF);\n"
    "  NEAR = cam.d * 0.02; }\n"
    "/* slope frame point -> camera coordinates (right, up, depth) */\n"
    "function cam3(p){ if (!ok(p)) return null;\n"
    "  var v = sub(world(p), E); return [dot(v, ER), dot(v, EU), dot(v, EF)]; }\n"
    "function scr(c){ return [cv.width / 2 + FL * c[0] / c[2], cv.height / 2 - FL * c[1] / c[2]]; }\n"
    "function cut(a, b){ var s = (NEAR - a[2]) / (b[2] - a[2]);\n"
    "  return [a[0] + s*(b[0]-a[0]), a[1] + s*(b[1]-a[1]), NEAR]; }\n"
    "/* a segment (slope frame) on the current path, clipped at the near plane */\n"
    "function seg(p, q){ var a = cam3(p), b = cam3(q); if (!a || !b) return;\n"
    "  if (a[2] < NEAR && b[2] < NEAR) return;\n"
    "  if (a[2] < NEAR) a = cut(a, b); else if (b[2] < NEAR) b = cut(b, a);\n"
    "  var s = scr(a), e = scr(b); cx.moveTo(s[0], s[1]); cx.lineTo(e[0], e[1]); }\n"
    "/* a closed polygon (slope frame) as a path, clipped at the near plane */\n"
    "function polygon(list){ var c = [], out = [], i;\n"
    "  for (i = 0; i < list.length; i++) { var a = cam3(list[i]); if (!a) return false; c.push(a); }\n"
    "  for (i = 0; i < c.length; i++) { var a = c[i], b = c[(i + 1) % c.length];\n"
    "    if (a[2] >= NEAR) out.push(a);\n"
    "    if ((a[2] >= NEAR) !== (b[2] >= NEAR)) out.push(cut(a, b)); }\n"
    "  if (out.length < 3) return false;\n"
    "  cx.beginPath();\n"
    "  out.forEach(function(a, k){ var s = scr(a); if (k) cx.lineTo(s[0], s[1]); else cx.moveTo(s[0], s[1]); });\n"
    "  cx.closePath(); return true; }\n"
    "/* a circle of radius r about the axis a through c */\n"
    "function ring(c, a, r){ var k = Math.abs(a[0]) < 0.6 ? [1, 0, 0] : [0, 1, 0];\n"
    "  var e1 = unit(cross(a, k)), e2 = cross(a, e1), l = [];\n"
    "  for (var i = 0; i < 48; i++) { var t = 2 * Math.PI * i / 48;\n"
    "    l.push(add(c, add(mul(e1, r * Math.cos(t)), mul(e2, r * Math.sin(t))))); }\n"
    "  return l; }\n"
    "/* the feet's tracks: the contact points while in stance, a point kept\n"
    " * where it moved by S/400 or a stance begins */\n"
    "var TR = M.contacts.map(function(ct, c){ var l = [], last = null, on = false;\n"
    "  if (!ct.foot) return l;\n"
    "  F.forEach(function(f, k){ var p = cpt(f, c);\n"
    "    if (!((f[ACT] >> c) & 1) || !ok(p)) { on = false; return; }\n"
    "    if (!on) { l.push({k: k, p: p, start: true}); last = p; on = true; return; }\n"
    "    var d = sub(p, last); if (dot(d, d) > S * S / 160000) { l.push({k: k, p: p}); last = p; } });\n"
    "  return l; });\n"
    "var mmax = 0; M.masses.forEach(function(q){ mmax = Math.max(mmax, q.m); });\n"
    "var cols = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b'];\n"
    "function target(f){ var x = 0, z = 0, n = 0;\n"
    "  if (follow) for (var i = 0; i < NB; i++) { var o = borg(f, i); if (ok(o)) { x += o[0]; z += o[2]; n++; } }\n"
    "  return n ? [x / n, CY, z / n] : [(X0 + X1) / 2, CY, (Z0 + Z1) / 2]; }\n"
    "function draw(fi){\n"
    "  var f = F[fi], i, c, T = target(f);\n"
    "  cx.setTransform(1, 0, 0, 1, 0, 0);\n"
    "  cx.fillStyle = '#f8fbff'; cx.fillRect(0, 0, cv.width, cv.height);\n"
    "  look(world(T));\n"
    "  cx.lineCap = 'round'; cx.lineJoin = 'round';\n"
    "  /* the floor: the slope plane y = 0, a grid fixed on it (every G near\n"
    "   * the target, every 5 G out to three camera distances) */\n"
    "  var K = Math.min(200, Math.max(NG, 5 * Math.ceil(3 * cam.d / G / 5)));\n"
    "  var gx = Math.round(T[0] / (5*G)) * 5*G, gz = Math.round(T[2] / (5*G)) * 5*G, h = K * G;\n"
    "  if (polygon([[gx-h, 0, gz-h], [gx+h, 0, gz-h], [gx+h, 0, gz+h], [gx-h, 0, gz+h]])) {\n"
    "    cx.fillStyle = '#e6e0d2'; cx.fill(); }\n"
    "  cx.strokeStyle = '#c4b99f'; cx.lineWidth = 1; cx.beginPath();\n"
    "  for (i = -K; i <= K; i++) { var e = i % 5 ? NG * G : h; if (Math.abs(i) > NG && i % 5) continue;\n"
    "    seg([gx + i*G, 0, gz-e], [gx + i*G, 0, gz+e]); seg([gx-e, 0, gz + i*G], [gx+e, 0, gz + i*G]); }\n"
    "  cx.stroke();\n"
    "  cx.strokeStyle = '#8f8160'; cx.beginPath(); seg([gx-h, 0, 0], [gx+h, 0, 0]); cx.stroke();\n"
    "  /* tracks so far */\n"
    "  for (c = 0; c < NCT; c++) {\n"
    "    var tr = TR[c], col = cols[M.contacts[c].body % cols.length];\n"
    "    cx.strokeStyle = col; cx.fillStyle = col; cx.globalAlpha = 0.55; cx.lineWidth = 2; cx.beginPath();\n"
    "    for (i = 0; i < tr.length && tr[i].k <= fi; i++) {\n"
    "      if (tr[i].start) { var a = cam3(tr[i].p); if (a && a[2] > NEAR) { var s = scr(a);\n"
    "        cx.moveTo(s[0] + 2.5, s[1]); cx.arc(s[0], s[1], 2.5, 0, 2*Math.PI); } }\n"
    "      else seg(tr[i-1].p, tr[i].p);\n"
    "    }\n"
    "    cx.stroke(); cx.globalAlpha = 1;\n"
    "  }\n"
    "  /* bodies: origin to children, contact centres (a point foot: the\n"
    "   * point), masses */\n"
    "  for (i = 0; i < NB; i++) {\n"
    "    var o = borg(f, i);\n"
    "    cx.strokeStyle = cols[i % cols.length]; cx.lineWidth = 3; cx.beginPath();\n"
    "    M.bodies.forEach(function(b, j){ if (b.parent === i) seg(o, borg(f, j)); });\n"
    "    for (c = 0; c < NCT; c++) if (M.contacts[c].body === i && M.contacts[c].foot)\n"
    "      seg(o, M.contacts[c].kind === 'point' ? cpt(f, c) : ccen(f, c));\n"
    "    for (c = 0; c < NM; c++) if (M.masses[c].body === i) seg(o, mpos(f, c));\n"
    "    cx.stroke();\n"
    "  }\n"
    "  /* feet: discs, tori and circles in their plane (a spoke shows the\n"
    "   * spin), spheres as circles, points as dots; a foot in stance filled */\n"
    "  for (c = 0; c < NCT; c++) {\n"
    "    var ct = M.contacts[c], on = (f[ACT] >> c) & 1, ce = ccen(f, c), r = crad(f, c), ax = unit(caxis(f, c));\n"
    "    if (!ct.foot || !ok(ce)) continue;\n"
    "    cx.strokeStyle = cols[ct.body % cols.length];\n"
    "    if (ax && r > 0) {\n"
    "      var rg = ring(ce, ax, r), d = cam3(ce), tb = ctube(f, c);\n"
    "      if (polygon(rg)) {\n"
    "        if (on) { cx.fillStyle = 'rgba(0,0,0,0.14)'; cx.fill(); }\n"
    "        if (tb > 0 && d && d[2] > NEAR) {   /* a torus: its tube as a wide pale band */\n"
    "          cx.globalAlpha = 0.35; cx.lineWidth = Math.max(2, 2 * FL * tb / d[2]); cx.stroke(); cx.globalAlpha = 1; }\n"
    "        cx.lineWidth = 2; cx.stroke();\n"
    "      }\n"
    "      /* a spoke fixed in the body: R times the body-frame unit vector\n"
    "       * across the axis */\n"
    "      var b0 = OB + 12*ct.body, R = f.slice(b0 + 3, b0 + 12);\n"
    "      var ab = [R[0]*ax[0] + R[3]*ax[1] + R[6]*ax[2], R[1]*ax[0] + R[4]*ax[1] + R[7]*ax[2],\n"
    "                R[2]*ax[0] + R[5]*ax[1] + R[8]*ax[2]];\n"
    "      var eb = unit(cross(ab, Math.abs(ab[0]) < 0.6 ? [1, 0, 0] : [0, 1, 0]));\n"
    "      if (eb) { var w = [dot(R.slice(0, 3), eb), dot(R.slice(3, 6), eb), dot(R.slice(6, 9), eb)];\n"
    "        cx.lineWidth = 1.5; cx.beginPath(); seg(sub(ce, mul(w, r)), add(ce, mul(w, r))); cx.stroke(); }\n"
    "    } else {\n"
    "      var q = cam3(r > 0 ? ce : cpt(f, c));\n"
    "      if (!q || q[2] <= NEAR) continue;\n"
    "      var s = scr(q), rr = r > 0 ? FL * r / q[2] : 3.5;\n"
    "      cx.lineWidth = 2; cx.beginPath(); cx.arc(s[0], s[1], Math.max(rr, 2), 0, 2*Math.PI);\n"
    "      if (on) { cx.fillStyle = r > 0 ? 'rgba(0,0,0,0.14)' : cx.strokeStyle; cx.fill(); }\n"
    "      cx.stroke();\n"
    "    }\n"
    "  }\n"
    "  /* point masses: dots sized by mass */\n"
    "  cx.fillStyle = '#222';\n"
    "  for (c = 0; c < NM; c++) {\n"
    "    var q = cam3(mpos(f, c)); if (!q || q[2] <= NEAR) continue;\n"
    "    var s = scr(q), rr = 2.5 + 6 * Math.sqrt(mmax > 0 ? M.masses[c].m / mmax : 1);\n"
    "    cx.beginPath(); cx.arc(s[0], s[1], rr, 0, 2*Math.PI); cx.fill();\n"
    "  }\n"
    "  var st = 0; M.steps.forEach(function(t){ if (t <= f[0] + 1e-12) st++; });\n"
    "  cx.fillStyle = '#222'; cx.font = '14px sans-serif';\n"
    "  cx.fillText(M.name + '   t = ' + f[0].toFixed(3) + ' s   step ' + st + ' of ' + M.steps.length, 10, 20);\n"
    "  cx.fillStyle = '#888'; cx.font = '11px sans-serif';\n"
    "  cx.fillText('drag: rotate   wheel or pinch: zoom   grid ' + G + ' m', 10, cv.height - 8);\n"
    "  tlab.textContent = 't = ' + f[0].toFixed(3) + ' s';\n"
    "  slider.value = fi;\n"
    "}\n";

/* the 3D view's camera control, after the clock */
static const char page_camera3[] =
    "/* the camera: drag (one pointer) orbits, wheel, pinch and buttons zoom */\n"
    "function redraw(){ draw(frameAt(now)); }\n"
    "function zoom(k){ cam.d = Math.max(D0 / 50, Math.min(D0 * 50, cam.d * k)); redraw(); }\n"
    "var ptr = {};\n"
    "function spread(){ var k = Object.keys(ptr); if (k.length !== 2) return 0;\n"
    "  var a = ptr[k[0]], b = ptr[k[1]]; return Math.sqrt((a[0]-b[0])*(a[0]-b[0]) + (a[1]-b[1])*(a[1]-b[1])); }\n"
    "var pinch = 0;\n"
    "cv.addEventListener('pointerdown', function(e){ ptr[e.pointerId] = [e.clientX, e.clientY];\n"
    "  try { cv.setPointerCapture(e.pointerId); } catch (x) {}\n"
    "  pinch = spread(); e.preventDefault(); });\n"
    "cv.addEventListener('pointermove', function(e){ var p = ptr[e.pointerId]; if (!p) return;\n"
    "  var n = Object.keys(ptr).length;\n"
    "  if (n === 1) { cam.az -= (e.clientX - p[0]) * 0.01;\n"
    "    cam.el = Math.max(-1.5, Math.min(1.5, cam.el + (e.clientY - p[1]) * 0.01)); }\n"
    "  ptr[e.pointerId] = [e.clientX, e.clientY];\n"
    "  if (n === 2) { var s = spread();\n"
    "    if (pinch > 0 && s > 0) cam.d = Math.max(D0 / 50, Math.min(D0 * 50, cam.d * pinch / s)); pinch = s; }\n"
    "  redraw(); });\n"
    "function up(e){ delete ptr[e.pointerId]; pinch = spread(); }\n"
    "cv.addEventListener('pointerup', up); cv.addEventListener('pointercancel', up);\n"
    "cv.addEventListener('wheel', function(e){ e.preventDefault();\n"
    "  zoom(Math.exp(Math.max(-5, Math.min(5, e.deltaY * 0.0015)))); }, {passive: false});\n"
    "zin.onclick = function(){ zoom(1 / 1.25); };\n"
    "zout.onclick = function(){ zoom(1.25); };\n"
    "home.onclick = function(){ cam.az = AZ0; cam.el = EL0; cam.d = D0; redraw(); };\n";

/* every string inside the <script>: a name cannot close the script element
 * (json_str_script escapes <, >, & and U+2028/2029) */
static void json_name(FILE *f, const char *s) { json_str_script(f, s); }

static int write_page(FILE *f, const mbd_model *m, const plot_trace *tr, double slope, const char *slope_name,
                      const cli_record *rec, const char *output)
{
  const int nc = tr->ncol, d3 = m->draw3 >= 0;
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
  if (d3) fputs(", \"dim\": 3,\n\"bodies\": [", f);
  else fprintf(f, ", \"dc\": %d, \"dm\": %d,\n\"bodies\": [", m->draw_contacts, m->draw_masses);
  for (int b = 0; b < m->nbody; b++) {
    fprintf(f, "%s{\"name\": ", b ? ", " : "");
    json_name(f, m->bodies[b].name);
    fprintf(f, ", \"parent\": %d}", m->bodies[b].parent);
  }
  fputs("],\n\"contacts\": [", f);
  for (int c = 0; c < m->nc; c++) {
    fprintf(f, "%s{\"name\": ", c ? ", " : "");
    json_name(f, m->contacts[c].name);
    if (d3)
      fprintf(f, ", \"body\": %d, \"foot\": %s}", m->contacts[c].body, m->contacts[c].is_foot ? "true" : "false");
    else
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
  /* frames: [t, active bits, draw outputs...] at FPS per simulated second
   * (a spatial model: its 3D drawing alone) */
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
    for (int i = d3 ? m->draw3 : 0; i < m->n_draw; i++) {
      double v = a[tr->col_draw + i] + s * (b[tr->col_draw + i] - a[tr->col_draw + i]);
      if (isfinite(v)) fprintf(f, ",%.5f", fabs(v) < 5e-6 ? 0.0 : v);
      else fputs(",null", f);
    }
    fputs(k + 1 < nf ? "],\n" : "]\n", f);
  }
  fputs("];\n</script>\n", f);
  fputs(page_player_head, f);
  fputs(d3 ? page_draw3 : page_draw2, f);
  fputs(page_clock, f);
  if (d3) fputs(page_camera3, f);
  fputs(page_ticker, f);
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
