/* Displaces a closed box (20 × 10 × 6 mm, off-centre) through the C API with box mapping, and an
 * open UV-mapped quad with uv mapping, by a texture folder's height; writes each result's
 * vertices and triangles as raw data for the harness (which compares them with the Rust API's and
 * checks the box is still closed), prints the counts and reports, and checks every misuse. The box's
 * render-time displacement (mt_displace_render) is printed for the harness to compare too.
 *
 * usage: displace TEXTURE_DIR OUT_DIR */
#include "expect.h"

static void write_mesh(const mt_mesh *mesh, const char *out_dir, const char *tag) {
    mt_mesh_info info = write_mesh_raw(mesh, out_dir, tag);
    printf("%s vertices %zu triangles %zu has_uvs %u has_colors %u\n", tag, info.vertex_count,
           info.triangle_count, (unsigned)info.has_uvs, (unsigned)info.has_colors);
}

/* The box's corners and its 12 triangles, counter-clockwise seen from outside. */
static const double box_positions[8 * 3] = {
    3, -2, 1, 23, -2, 1, 23, 8, 1, 3, 8, 1, 3, -2, 7, 23, -2, 7, 23, 8, 7, 3, 8, 7,
};
static const uint32_t box_triangles[12 * 3] = {
    0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
    1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7,
};

/* A 12 × 8 mm quad of two triangles with UVs 0..1.5 × 0..1. */
static const double quad_positions[4 * 3] = {0, 0, 0, 12, 0, 0, 12, 8, 0, 0, 8, 0};
static const uint32_t quad_triangles[2 * 3] = {0, 1, 2, 0, 2, 3};
static const double quad_uvs[4 * 2] = {0, 0, 1.5, 0, 1.5, 1, 0, 1};

static void misuse(const mt_texture *texture, const mt_design *box) {
    mt_mesh *never = NULL;
    mt_displace_options options = mt_displace_options_default();
    EXPECT(mt_displace(NULL, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_NULL_ARGUMENT,
           "`texture` is NULL");
    EXPECT(mt_displace(texture, NULL, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_NULL_ARGUMENT,
           "`design` is NULL");
    EXPECT(mt_displace(texture, box, NULL, NULL, NULL, NULL, &never, NULL), MT_STATUS_NULL_ARGUMENT,
           "`options` is NULL");
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, NULL, NULL), MT_STATUS_NULL_ARGUMENT,
           "`out_mesh` is NULL");
    options.mapping = 9;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_INVALID_ARGUMENT,
           "`options.mapping` is 9: expected MT_MAPPING_PLANAR (0)");
    options = mt_displace_options_default();
    options.origin_given = 2;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_INVALID_ARGUMENT,
           "`options.origin_given` is 2");
    options = mt_displace_options_default();
    options.tile_width_mm = -1.0;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_PARAMETER,
           "`options.tile_width_mm` or `options.tile_height_mm`: -1 mm; must be finite and > 0");
    options = mt_displace_options_default();
    options.max_faces = 4;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_PARAMETER,
           "`options.max_faces`: 4, but the design already has 12 triangles");
    options = mt_displace_options_default();
    options.relief_exaggeration = 0.0;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_PARAMETER,
           "`options.relief_exaggeration`");
    options = mt_displace_options_default();
    options.mapping = MT_MAPPING_UV;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_PARAMETER,
           "`options.mapping`: uv needs texture coordinates");
    mt_design broken = *box;
    broken.positions = NULL;
    options = mt_displace_options_default();
    EXPECT(mt_displace(texture, &broken, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_NULL_ARGUMENT,
           "`design.positions` is NULL");
    uint32_t out_of_range[3] = {0, 1, 8};
    broken = *box;
    broken.triangles = out_of_range;
    broken.triangle_count = 1;
    EXPECT(mt_displace(texture, &broken, &options, NULL, NULL, NULL, &never, NULL), MT_STATUS_PARAMETER,
           "`design`: triangle 0 has vertex indices [0, 1, 8], but there are 8 vertices");
    mt_texture *no_tile = NULL;
    mt_render_mapping mapping;
    EXPECT(mt_displace_render(texture, box, &options, NULL, &mapping), MT_STATUS_NULL_ARGUMENT,
           "`out_tile` is NULL");
    EXPECT(mt_displace_render(texture, box, &options, &no_tile, NULL), MT_STATUS_NULL_ARGUMENT,
           "`out_mapping` is NULL");
    options.mapping = MT_MAPPING_UV;
    EXPECT(mt_displace_render(texture, box, &options, &no_tile, &mapping), MT_STATUS_PARAMETER,
           "`options.mapping`: uv needs texture coordinates");
    EXPECT_TRUE(no_tile == NULL);
    options = mt_displace_options_default();
    int32_t cancel = 1;
    EXPECT(mt_displace(texture, box, &options, NULL, NULL, &cancel, &never, NULL), MT_STATUS_CANCELLED, "");
    EXPECT_TRUE(never == NULL);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s TEXTURE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    mt_texture *texture = NULL;
    CHECK(mt_texture_open(argv[1], &texture));

    mt_design box = {box_positions, 8, box_triangles, 12, NULL};
    mt_displace_options options = mt_displace_options_default();
    options.mapping = MT_MAPPING_BOX;
    options.tile_width_mm = 4.0;
    options.relief_exaggeration = 10.0;
    options.max_faces = 40000;
    mt_mesh *mesh = NULL;
    mt_displace_report report;
    CHECK(mt_displace(texture, &box, &options, NULL, NULL, NULL, &mesh, &report));
    write_mesh(mesh, argv[2], "box");
    mt_mesh_free(mesh);
    printf("box_report welded %zu passes %zu longest_edge_mm %.17g offset_mm %.17g %.17g tile_mm %.17g %.17g "
           "stopped %u\n",
           report.welded_vertices, report.passes, report.longest_edge_mm, report.offset_min_mm,
           report.offset_max_mm, report.tile_width_mm, report.tile_height_mm,
           (unsigned)report.stopped_at_face_budget);

    mt_texture *tile = NULL;
    mt_render_mapping mapping;
    CHECK(mt_displace_render(texture, &box, &options, &tile, &mapping));
    mt_texture_free(tile);
    printf("box_render mapping %u origin_x_mm %.17g origin_y_mm %.17g origin_z_mm %.17g z_interval_mm %.17g %.17g "
           "repeat %.17g %.17g black_mm %.17g white_mm %.17g tile_width_mm %.17g exact %u\n",
           mapping.mapping, mapping.origin_mm[0], mapping.origin_mm[1], mapping.origin_mm[2],
           mapping.z_interval_mm[0], mapping.z_interval_mm[1], mapping.repeat[0], mapping.repeat[1],
           mapping.black_mm, mapping.white_mm, mapping.tile_width_mm, (unsigned)mapping.exact);

    mt_design quad = {quad_positions, 4, quad_triangles, 2, quad_uvs};
    options = mt_displace_options_default();
    options.mapping = MT_MAPPING_UV;
    options.tile_width_mm = 8.0;
    options.max_faces = 5000;
    options.unit_mm = 10.0; /* the quad is in cm */
    CHECK(mt_displace(texture, &quad, &options, NULL, NULL, NULL, &mesh, NULL));
    write_mesh(mesh, argv[2], "quad");
    mt_mesh_free(mesh);

    misuse(texture, &box);
    mt_texture_free(texture);
    printf("displace: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
