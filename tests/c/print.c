/* Builds printable solids of a texture folder's preview (a quarter of its pixels per side, which
 * keeps this quick under memcheck) through the C API — 5:1 on a 2 mm base adaptive to 5 µm, and
 * the grid with the relief doubled under a 0.4 mm nozzle — writes their meshes as raw data and
 * the solids as 3MF (with the report) and STL for the harness, which compares them with the Rust
 * API's, and checks every misuse.
 *
 * usage: print TEXTURE_DIR OUT_DIR */
#include "expect.h"

static void build(const mt_texture *texture, const mt_print_options *options, const char *out_dir,
                  const char *tag, const char *file, const char *report) {
    mt_solid *solid = NULL;
    CHECK(mt_print_solid(texture, options, NULL, NULL, NULL, &solid));
    mt_solid_info info;
    CHECK(mt_solid_get_info(solid, &info));
    write_mesh_raw(mt_solid_mesh(solid), out_dir, tag);
    printf("%s top_triangles %zu deviation_um %.17g volume_mm3 %.17g extents_mm %.17g %.17g %.17g\n", tag,
           info.top_triangles, info.deviation_um, info.volume_mm3, info.extent_x_mm, info.extent_y_mm,
           info.extent_z_mm);
    char path[4096], report_path[4096];
    snprintf(path, sizeof path, "%s/%s", out_dir, file);
    if (report != NULL) {
        snprintf(report_path, sizeof report_path, "%s/%s", out_dir, report);
    }
    CHECK(mt_solid_write(solid, path, report == NULL ? NULL : report_path, 0));
    EXPECT(mt_solid_write(solid, path, NULL, 0), MT_STATUS_OUTPUT_EXISTS, "already exists");
    mt_solid_free(solid);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s TEXTURE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    mt_texture *opened = NULL;
    CHECK(mt_texture_open(argv[1], &opened));
    mt_texture *texture = NULL;
    CHECK(mt_texture_downsample(opened, 4, &texture));
    mt_texture_free(opened);

    mt_print_options options = mt_print_options_default();
    build(texture, &options, argv[2], "adaptive", "solid.3mf", "solid.json");
    options.max_error_um = 0.0;
    options.relief_exaggeration = 2.0;
    options.nozzle_mm = 0.4;
    build(texture, &options, argv[2], "grid", "solid.stl", NULL);

    mt_solid *never = NULL;
    options = mt_print_options_default();
    options.scale = 0.0;
    EXPECT(mt_print_solid(texture, &options, NULL, NULL, NULL, &never), MT_STATUS_PARAMETER,
           "`options.scale`: 0; must be finite, > 0 and at most 1000");
    options = mt_print_options_default();
    options.base_mm = -1.0;
    EXPECT(mt_print_solid(texture, &options, NULL, NULL, NULL, &never), MT_STATUS_PARAMETER, "`options.base_mm`");
    options = mt_print_options_default();
    options.nozzle_mm = -0.4;
    EXPECT(mt_print_solid(texture, &options, NULL, NULL, NULL, &never), MT_STATUS_PARAMETER, "`options.nozzle_mm`");
    options = mt_print_options_default();
    options.max_triangles = 1;
    EXPECT(mt_print_solid(texture, &options, NULL, NULL, NULL, &never), MT_STATUS_PARAMETER,
           "`options.max_triangles`");
    options = mt_print_options_default();
    EXPECT(mt_print_solid(NULL, &options, NULL, NULL, NULL, &never), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    EXPECT(mt_print_solid(texture, NULL, NULL, NULL, NULL, &never), MT_STATUS_NULL_ARGUMENT, "`options` is NULL");
    int32_t cancel = 1;
    EXPECT(mt_print_solid(texture, &options, NULL, NULL, &cancel, &never), MT_STATUS_CANCELLED, "");
    EXPECT_TRUE(never == NULL);
    EXPECT_TRUE(mt_solid_mesh(NULL) == NULL);
    mt_solid_info info;
    EXPECT(mt_solid_get_info(NULL, &info), MT_STATUS_NULL_ARGUMENT, "`solid` is NULL");
    mt_solid *solid = NULL;
    CHECK(mt_print_solid(texture, &options, NULL, NULL, NULL, &solid));
    char path[4096];
    snprintf(path, sizeof path, "%s/solid.obj", argv[2]);
    EXPECT(mt_solid_write(solid, path, NULL, 0), MT_STATUS_PARAMETER, "`out`:");
    snprintf(path, sizeof path, "%s/other.stl", argv[2]);
    EXPECT(mt_solid_write(solid, path, "/tmp/elsewhere/report.json", 0), MT_STATUS_PARAMETER,
           "`report`: /tmp/elsewhere/report.json must be in the folder of the solid");
    EXPECT(mt_solid_write(solid, path, NULL, 2), MT_STATUS_INVALID_ARGUMENT, "`replace` is 2");
    mt_solid_free(solid);
    mt_solid_free(NULL);
    mt_texture_free(texture);
    printf("print: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
