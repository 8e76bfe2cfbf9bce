/* mbd-run/cairo_dl.h — libcairo opened with dlopen on the first picture.
 *
 * Only plots, animations' pictures and rerun's PNG comparison need cairo;
 * linking it would load it and its fourteen dependencies (pixman, fontconfig,
 * freetype, png, X11/xcb, ...) into every run, about 6 ms of every
 * `mbd-run --version` or `fixedpoint` (issue 16, item 4).  So mbd-run is
 * compiled against cairo's headers but not linked with it: the functions it
 * uses are pointers in one table, filled by plot_cairo_load() from the
 * library named at configure time (MBD_CAIRO_SONAME, default
 * libcairo.so.2; $MBD_LIBCAIRO overrides it).  The file that includes this
 * header after cairo's own calls cairo_xxx(...) as before: a macro turns
 * it into plot_cairo.xxx(...). */
#ifndef MBD_RUN_CAIRO_DL_H
#define MBD_RUN_CAIRO_DL_H

#include <cairo.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>

/* every cairo function mbd-run calls */
#define PLOT_CAIRO_FUNCS(X)                                                                          \
  X(arc) X(clip) X(create) X(destroy) X(fill) X(fill_preserve) X(image_surface_create)             \
  X(image_surface_create_from_png_stream) X(image_surface_get_data) X(image_surface_get_height)    \
  X(image_surface_get_stride) X(image_surface_get_width) X(line_to) X(move_to) X(new_path)         \
  X(new_sub_path) X(paint) X(pdf_surface_create_for_stream) X(pdf_surface_set_metadata)            \
  X(rectangle) X(restore) X(rotate) X(save) X(scale) X(select_font_face) X(set_antialias)          \
  X(set_dash) X(set_font_size) X(set_line_cap) X(set_line_join) X(set_line_width)                 \
  X(set_source_rgb) X(set_source_rgba) X(show_text) X(status_to_string) X(stroke)                 \
  X(surface_destroy) X(surface_finish) X(surface_status) X(surface_write_to_png_stream)           \
  X(svg_surface_create_for_stream) X(text_extents) X(translate)

typedef struct plot_cairo_table {
#define PLOT_CAIRO_MEMBER(f) __typeof__(cairo_##f) *f;
  PLOT_CAIRO_FUNCS(PLOT_CAIRO_MEMBER)
#undef PLOT_CAIRO_MEMBER
} plot_cairo_table;

extern plot_cairo_table plot_cairo;

/* Open the library and fill the table (once; later calls return the first
 * answer).  0 on success; -1 after printing one error line that names the
 * library, the loader's reason and the Debian package. */
int plot_cairo_load(void);

#define cairo_arc plot_cairo.arc
#define cairo_clip plot_cairo.clip
#define cairo_create plot_cairo.create
#define cairo_destroy plot_cairo.destroy
#define cairo_fill plot_cairo.fill
#define cairo_fill_preserve plot_cairo.fill_preserve
#define cairo_image_surface_create plot_cairo.image_surface_create
#define cairo_image_surface_create_from_png_stream plot_cairo.image_surface_create_from_png_stream
#define cairo_image_surface_get_data plot_cairo.image_surface_get_data
#define cairo_image_surface_get_height plot_cairo.image_surface_get_height
#define cairo_image_surface_get_stride plot_cairo.image_surface_get_stride
#define cairo_image_surface_get_width plot_cairo.image_surface_get_width
#define cairo_line_to plot_cairo.line_to
#define cairo_move_to plot_cairo.move_to
#define cairo_new_path plot_cairo.new_path
#define cairo_new_sub_path plot_cairo.new_sub_path
#define cairo_paint plot_cairo.paint
#define cairo_pdf_surface_create_for_stream plot_cairo.pdf_surface_create_for_stream
#define cairo_pdf_surface_set_metadata plot_cairo.pdf_surface_set_metadata
#define cairo_rectangle plot_cairo.rectangle
#define cairo_restore plot_cairo.restore
#define cairo_rotate plot_cairo.rotate
#define cairo_save plot_cairo.save
#define cairo_scale plot_cairo.scale
#define cairo_select_font_face plot_cairo.select_font_face
#define cairo_set_antialias plot_cairo.set_antialias
#define cairo_set_dash plot_cairo.set_dash
#define cairo_set_font_size plot_cairo.set_font_size
#define cairo_set_line_cap plot_cairo.set_line_cap
#define cairo_set_line_join plot_cairo.set_line_join
#define cairo_set_line_width plot_cairo.set_line_width
#define cairo_set_source_rgb plot_cairo.set_source_rgb
#define cairo_set_source_rgba plot_cairo.set_source_rgba
#define cairo_show_text plot_cairo.show_text
#define cairo_status_to_string plot_cairo.status_to_string
#define cairo_stroke plot_cairo.stroke
#define cairo_surface_destroy plot_cairo.surface_destroy
#define cairo_surface_finish plot_cairo.surface_finish
#define cairo_surface_status plot_cairo.surface_status
#define cairo_surface_write_to_png_stream plot_cairo.surface_write_to_png_stream
#define cairo_svg_surface_create_for_stream plot_cairo.svg_surface_create_for_stream
#define cairo_text_extents plot_cairo.text_extents
#define cairo_translate plot_cairo.translate

#endif
