/* Misuse of the C API: NULL handles and pointers, short buffers, bad enum values, a missing
 * folder, a corrupt image, bad memory images, cancellation. Each call must return the right
 * status with a message naming what is wrong, leave out-pointers alone, and not crash.
 *
 * usage: misuse CAPTURE_DIR CORRUPT_CAPTURE_DIR SCRATCH_DIR */
#include <string.h>

#include "expect.h"

/* A sentinel no call may write over. */
#define UNTOUCHED ((void *)&checks)

static void on_progress(void *user_data, double fraction, const char *stage) {
    (void)fraction;
    char *first_stage = user_data;
    if (first_stage[0] == '\0') {
        strncpy(first_stage, stage, 31);
    }
}

static void last_error_rules(void) {
    mt_capture *capture = UNTOUCHED;
    EXPECT(mt_capture_open(NULL, &capture), MT_STATUS_NULL_ARGUMENT, "`folder` is NULL");
    size_t length = mt_last_error_length();
    EXPECT_TRUE(length == strlen("`folder` is NULL") + 1);
    char small[4] = "xyz";
    EXPECT_TRUE(mt_last_error(small, sizeof small) == MT_STATUS_BUFFER_TOO_SMALL);
    EXPECT_TRUE(strcmp(small, "xyz") == 0);
    EXPECT_TRUE(mt_last_error(NULL, 100) == MT_STATUS_NULL_ARGUMENT);
    /* Reading the message does not change it. */
    EXPECT_TRUE(mt_last_error_length() == length);
    mt_mesh_options defaults = mt_mesh_options_default();
    EXPECT_TRUE(defaults.step == 1 && defaults.max_error_um == 0.0 && defaults.max_triangles == 0);
    /* The command line's default: every mesh format, adaptive to 1 µm. */
    mt_export_options export_defaults = mt_export_options_default();
    EXPECT_TRUE(export_defaults.mesh_obj == 1 && export_defaults.mesh_ply == 1 && export_defaults.mesh_stl == 1);
    EXPECT_TRUE(export_defaults.mesh.max_error_um == 1.0 && export_defaults.mesh.step == 1);
    /* A successful call clears it. */
    mt_reconstruct_options options = mt_reconstruct_options_default();
    (void)options;
    mt_capture_free(NULL);
    EXPECT_TRUE(mt_last_error_length() == 1);
    EXPECT_TRUE(capture == UNTOUCHED);
}

static void null_handles_and_out_pointers(const char *capture_dir) {
    mt_capture *capture = UNTOUCHED;
    EXPECT(mt_capture_open(capture_dir, NULL), MT_STATUS_NULL_ARGUMENT, "`out_capture` is NULL");
    EXPECT(mt_capture_from_memory(NULL, &capture), MT_STATUS_NULL_ARGUMENT, "`desc` is NULL");
    EXPECT(mt_capture_open_with_profile(capture_dir, NULL, &capture), MT_STATUS_NULL_ARGUMENT,
           "`profile` is NULL");
    EXPECT(mt_capture_open_with_profile(capture_dir, "/nonexistent/profile.json", &capture), MT_STATUS_IO,
           "/nonexistent/profile.json");
    mt_capture_info capture_info;
    EXPECT(mt_capture_get_info(NULL, &capture_info), MT_STATUS_NULL_ARGUMENT, "`capture` is NULL");
    mt_reconstruct_options options = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = UNTOUCHED;
    EXPECT(mt_reconstruct(NULL, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_NULL_ARGUMENT,
           "`capture` is NULL");
    mt_reconstruction_info info;
    EXPECT(mt_reconstruction_get_info(NULL, &info), MT_STATUS_NULL_ARGUMENT, "`reconstruction` is NULL");
    EXPECT_TRUE(mt_reconstruction_texture(NULL) == NULL);
    mt_texture_info texture_info;
    EXPECT(mt_texture_get_info(NULL, &texture_info), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    float value;
    EXPECT(mt_texture_copy_height_mm(NULL, &value, 1), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    mt_texture *texture = UNTOUCHED;
    EXPECT(mt_texture_open(NULL, &texture), MT_STATUS_NULL_ARGUMENT, "`folder` is NULL");
    EXPECT(mt_texture_open("/nonexistent/texture", &texture), MT_STATUS_IO, "/nonexistent/texture");
    EXPECT(mt_texture_downsample(NULL, 2, &texture), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    EXPECT_TRUE(texture == UNTOUCHED);
    mt_texture_free(NULL);
    mt_mesh_options mesh_options = mt_mesh_options_default();
    mt_mesh *mesh = UNTOUCHED;
    EXPECT(mt_mesh_build(NULL, &mesh_options, &mesh), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    mt_mesh_info mesh_info;
    EXPECT(mt_mesh_get_info(NULL, &mesh_info), MT_STATUS_NULL_ARGUMENT, "`mesh` is NULL");
    EXPECT(mt_mesh_copy_vertices_mm(NULL, &value, 1), MT_STATUS_NULL_ARGUMENT, "`mesh` is NULL");
    mt_texture_statistics stats;
    EXPECT(mt_texture_map_statistics(NULL, MT_MAP_HEIGHT_MM, &stats), MT_STATUS_NULL_ARGUMENT,
           "`texture` is NULL");
    mt_export_options export_options = mt_export_options_default();
    EXPECT(mt_write_outputs(NULL, "/tmp/never", &export_options), MT_STATUS_NULL_ARGUMENT,
           "`reconstruction` is NULL");
    EXPECT_TRUE(capture == UNTOUCHED && reconstruction == UNTOUCHED && mesh == UNTOUCHED);
    mt_capture_free(NULL);
    mt_reconstruction_free(NULL);
    mt_mesh_free(NULL);
}

static void bad_folders(const char *corrupt_dir) {
    mt_capture *capture = UNTOUCHED;
    EXPECT(mt_capture_open("/nonexistent/microtexture-capture", &capture), MT_STATUS_IO,
           "/nonexistent/microtexture-capture: capture folder not found");
    EXPECT(mt_capture_open(corrupt_dir, &capture), MT_STATUS_IMAGE, "led_3.png: cannot decode image");
    const char not_utf8[] = {'/', 't', 'm', 'p', '/', (char)0xff, 0};
    EXPECT(mt_capture_open(not_utf8, &capture), MT_STATUS_INVALID_ARGUMENT, "`folder` is not valid UTF-8");
    EXPECT_TRUE(capture == UNTOUCHED);
}

/* Bad analysis options: each refused naming the field, the result left alone. */
static void bad_analyses(const mt_texture *texture, const char *scratch_dir) {
    mt_analysis analysis;
    memset(&analysis, 0xA5, sizeof analysis);
    const mt_analysis untouched = analysis;
    mt_analysis_options options = mt_analysis_options_default();
    EXPECT(mt_analyze(NULL, &options, &analysis), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    EXPECT(mt_analyze(texture, NULL, &analysis), MT_STATUS_NULL_ARGUMENT, "`options` is NULL");
    EXPECT(mt_analyze(texture, &options, NULL), MT_STATUS_NULL_ARGUMENT, "`out_analysis` is NULL");
    options.form = 3;
    EXPECT(mt_analyze(texture, &options, &analysis), MT_STATUS_INVALID_ARGUMENT,
           "`options.form` is 3: expected MT_FORM_NONE (0) or MT_FORM_PLANE (1) or MT_FORM_POLYNOMIAL (2)");
    options = mt_analysis_options_default();
    options.form = MT_FORM_POLYNOMIAL;
    options.form_degree = 11;
    EXPECT(mt_analyze(texture, &options, &analysis), MT_STATUS_PARAMETER,
           "invalid form: a polynomial of degree 11: expected 1..=10");
    options = mt_analysis_options_default();
    options.iso_nesting = 2;
    EXPECT(mt_analyze(texture, &options, &analysis), MT_STATUS_INVALID_ARGUMENT,
           "`options.iso_nesting` is 2: expected 0 (no) or 1 (yes)");
    options = mt_analysis_options_default();
    options.iso_nesting = 1;
    options.l_filter_mm = 1.0;
    EXPECT(mt_analyze(texture, &options, &analysis), MT_STATUS_PARAMETER, "iso_nesting");
    options = mt_analysis_options_default();
    options.s_filter_mm = 0.5;
    options.l_filter_mm = 0.2;
    EXPECT(mt_analyze(texture, &options, &analysis), MT_STATUS_PARAMETER, "l_filter_mm");
    options = mt_analysis_options_default();
    options.s_filter_mm = -1.0;
    EXPECT(mt_analyze(texture, &options, &analysis), MT_STATUS_PARAMETER, "s_filter_mm");
    EXPECT_TRUE(memcmp(&analysis, &untouched, sizeof analysis) == 0);

    char folder[4096];
    snprintf(folder, sizeof folder, "%s/analysis", scratch_dir);
    options = mt_analysis_options_default();
    mt_analysis_export_options export_options = mt_analysis_export_options_default();
    export_options.speed_mm_s = 0.0;
    EXPECT(mt_write_analysis(texture, &options, folder, &export_options), MT_STATUS_PARAMETER,
           "invalid speed_mm_s: 0");
    export_options = mt_analysis_export_options_default();
    export_options.plots = 7;
    EXPECT(mt_write_analysis(texture, &options, folder, &export_options), MT_STATUS_INVALID_ARGUMENT,
           "`export_options.plots` is 7");
    export_options = mt_analysis_export_options_default();
    EXPECT(mt_write_analysis(texture, &options, NULL, &export_options), MT_STATUS_NULL_ARGUMENT,
           "`folder` is NULL");
    EXPECT(mt_write_analysis(texture, &options, folder, NULL), MT_STATUS_NULL_ARGUMENT,
           "`export_options` is NULL");
    /* Nothing was written by the refusals; the second write into a folder needs replace. */
    FILE *file = fopen(folder, "r");
    EXPECT_TRUE(file == NULL);
    if (file != NULL) {
        fclose(file);
    }
    export_options.plots = 0;
    CHECK(mt_write_analysis(texture, &options, folder, &export_options));
    EXPECT(mt_write_analysis(texture, &options, folder, &export_options), MT_STATUS_OUTPUT_EXISTS,
           "analysis.json: already exists");
}

static void bad_options_and_buffers(const char *capture_dir, const char *scratch_dir) {
    mt_capture *capture = NULL;
    CHECK(mt_capture_open(capture_dir, &capture));
    mt_reconstruct_options options = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = UNTOUCHED;
    options.integration = 7;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.integration` is 7: expected MT_INTEGRATION_POISSON (0) or MT_INTEGRATION_FRANKOT_CHELLAPPA (1)");
    options = mt_reconstruct_options_default();
    options.solver = "shiny";
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.solver`: unknown solver `shiny`: expected one of `least-squares`, `robust`");
    options.solver = "\xff";
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.solver` is not valid UTF-8");
    EXPECT_TRUE(reconstruction == UNTOUCHED);
    /* The solvers by name: least squares first, exactly one default, each one accepted. */
    size_t solvers = mt_solver_count(), defaults = 0;
    EXPECT_TRUE(solvers >= 4);
    for (size_t i = 0; i < solvers; ++i) {
        mt_solver_info solver;
        CHECK(mt_solver_get(i, &solver));
        EXPECT_TRUE(solver.name != NULL && solver.summary != NULL && strlen(solver.summary) > 0);
        EXPECT_TRUE(i != 0 || strcmp(solver.name, "least-squares") == 0);
        defaults += solver.is_default;
    }
    EXPECT_TRUE(defaults == 1);
    mt_solver_info none;
    EXPECT(mt_solver_get(solvers, &none), MT_STATUS_INVALID_ARGUMENT, "solvers");
    EXPECT(mt_solver_get(0, NULL), MT_STATUS_NULL_ARGUMENT, "`out_info` is NULL");
    options = mt_reconstruct_options_default();
    options.remove_plane = 2;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.remove_plane` is 2: expected 0 (no) or 1 (yes)");
    options = mt_reconstruct_options_default();
    options.form = 5;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.form` is 5");
    options.form = MT_FORM_POLYNOMIAL;
    options.remove_plane = 1;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.remove_plane` is 1 and `options.form` is MT_FORM_POLYNOMIAL");
    options.remove_plane = 0;
    options.form_degree = 11;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_PARAMETER,
           "degree 11");
    options = mt_reconstruct_options_default();
    options.l_filter_mm = 0.01;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_PARAMETER,
           "l_filter_mm");
    options = mt_reconstruct_options_default();
    options.encoding = 9;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), MT_STATUS_INVALID_ARGUMENT,
           "`options.encoding` is 9");
    EXPECT(mt_reconstruct(capture, NULL, NULL, NULL, NULL, &reconstruction), MT_STATUS_NULL_ARGUMENT,
           "`options` is NULL");
    options = mt_reconstruct_options_default();
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, NULL), MT_STATUS_NULL_ARGUMENT,
           "`out_reconstruction` is NULL");

    /* Cancellation: the callback sees the first stage, then the flag stops the run. */
    char first_stage[32] = "";
    const int32_t cancel = 1;
    EXPECT(mt_reconstruct(capture, &options, on_progress, first_stage, &cancel, &reconstruction),
           MT_STATUS_CANCELLED, "cancelled");
    EXPECT_TRUE(strcmp(first_stage, "solve") == 0);
    EXPECT_TRUE(reconstruction == UNTOUCHED);

    /* A real reconstruction, on a quarter of the work: Frankot–Chellappa, plane removed. */
    options.integration = MT_INTEGRATION_FRANKOT_CHELLAPPA;
    options.remove_plane = 1;
    CHECK(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction));
    mt_capture_free(capture);
    const mt_texture *texture = mt_reconstruction_texture(reconstruction);
    mt_texture_info texture_info;
    CHECK(mt_texture_get_info(texture, &texture_info));
    size_t pixels = texture_info.width * texture_info.height;
    /* The texture's normals, albedo and height as floats; the reconstruction's also its residual
     * and confidence. */
    EXPECT_TRUE(texture_info.memory_bytes == pixels * (3 + 3 + 1) * sizeof(float));
    mt_reconstruction_info info;
    CHECK(mt_reconstruction_get_info(reconstruction, &info));
    EXPECT_TRUE(info.memory_bytes >= pixels * (3 + 3 + 1 + 1 + 1) * sizeof(float));
    float *buffer = checked_malloc(3 * pixels * sizeof(float));
    EXPECT(mt_texture_copy_height_mm(texture, buffer, pixels - 1), MT_STATUS_BUFFER_TOO_SMALL,
           "`buffer_len` is 307199, but the height (width × height) needs 307200 elements");
    EXPECT(mt_texture_copy_normals(texture, buffer, pixels), MT_STATUS_BUFFER_TOO_SMALL,
           "needs 921600 elements");
    EXPECT(mt_texture_copy_albedo(texture, NULL, 3 * pixels), MT_STATUS_NULL_ARGUMENT,
           "`buffer` is NULL");
    EXPECT(mt_reconstruction_get_info(reconstruction, NULL), MT_STATUS_NULL_ARGUMENT, "`out_info` is NULL");
    EXPECT(mt_texture_get_info(texture, NULL), MT_STATUS_NULL_ARGUMENT, "`out_info` is NULL");
    mt_texture *downsampled = UNTOUCHED;
    EXPECT(mt_texture_downsample(texture, 0, &downsampled), MT_STATUS_PARAMETER, "invalid factor: 0");
    EXPECT(mt_texture_downsample(texture, 300, &downsampled), MT_STATUS_PARAMETER, "leaving 2×2 pixels");
    EXPECT(mt_texture_downsample(texture, 2, NULL), MT_STATUS_NULL_ARGUMENT, "`out_texture` is NULL");
    EXPECT_TRUE(downsampled == UNTOUCHED);

    mt_mesh_options mesh_options = mt_mesh_options_default();
    mt_mesh *mesh = UNTOUCHED;
    mesh_options.step = 0;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER,
           "invalid mesh step: must be at least 1");
    mesh_options = mt_mesh_options_default();
    mesh_options.relief_exaggeration = -2.0;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER,
           "invalid relief exaggeration: -2; must be finite and > 0");
    mesh_options = mt_mesh_options_default();
    mesh_options.relief_exaggeration = 1e300;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER,
           "a mesh in f32 millimetres must stay within");
    mesh_options = mt_mesh_options_default();
    mesh_options.base_thickness_mm = 1e300;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER, "invalid mesh size");
    mesh_options = mt_mesh_options_default();
    mesh_options.base_thickness_mm = -1.0;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER, "invalid base thickness");
    EXPECT(mt_mesh_build(texture, NULL, &mesh), MT_STATUS_NULL_ARGUMENT, "`options` is NULL");
    EXPECT_TRUE(mesh == UNTOUCHED);
    mesh_options = mt_mesh_options_default();
    mesh_options.max_error_um = 1.0;
    mesh_options.step = 2;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER, "a step applies to the full grid only");
    mesh_options.step = 1;
    mesh_options.max_error_um = -1.0;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER, "must be finite and ≥ 0");
    mesh_options.max_error_um = 1.0;
    mesh_options.max_triangles = 1;
    EXPECT(mt_mesh_build(texture, &mesh_options, &mesh), MT_STATUS_PARAMETER, "must be at least 2");
    EXPECT_TRUE(mesh == UNTOUCHED);
    /* Adaptive to 1 µm: a small share of the grid's 2 × 639 × 479 triangles, within the budget. */
    mesh_options.max_triangles = 0;
    CHECK(mt_mesh_build(texture, &mesh_options, &mesh));
    mt_mesh_info adaptive_info;
    CHECK(mt_mesh_get_info(mesh, &adaptive_info));
    EXPECT_TRUE(adaptive_info.triangle_count > 2 && adaptive_info.triangle_count < 2 * 639 * 479 * 15 / 100);
    EXPECT_TRUE(adaptive_info.has_uvs == 1 && adaptive_info.has_colors == 1);
    mt_mesh_free(mesh);
    mesh_options.max_triangles = 1000;
    CHECK(mt_mesh_build(texture, &mesh_options, &mesh));
    CHECK(mt_mesh_get_info(mesh, &adaptive_info));
    EXPECT_TRUE(adaptive_info.triangle_count <= 1000);
    mt_mesh_free(mesh);
    mesh = UNTOUCHED;
    mesh_options = mt_mesh_options_default();
    mesh_options.step = 64;
    CHECK(mt_mesh_build(texture, &mesh_options, &mesh));
    mt_mesh_info mesh_info;
    CHECK(mt_mesh_get_info(mesh, &mesh_info));
    uint32_t indices[3];
    EXPECT(mt_mesh_copy_triangles(mesh, indices, 3), MT_STATUS_BUFFER_TOO_SMALL, "the triangles");
    EXPECT(mt_mesh_copy_uvs(mesh, buffer, 2 * mesh_info.vertex_count - 1), MT_STATUS_BUFFER_TOO_SMALL, "the UVs");
    EXPECT(mt_mesh_copy_colors(mesh, NULL, 3 * mesh_info.vertex_count), MT_STATUS_NULL_ARGUMENT, "`buffer` is NULL");
    EXPECT(mt_mesh_copy_vertices_mm(mesh, buffer, 3 * mesh_info.vertex_count - 3), MT_STATUS_BUFFER_TOO_SMALL,
           "the vertices");
    mt_mesh_free(mesh);

    mt_texture_statistics stats;
    EXPECT(mt_texture_map_statistics(texture, 5, &stats), MT_STATUS_INVALID_ARGUMENT,
           "`map` is 5: expected MT_MAP_HEIGHT_MM (0) or MT_MAP_ALBEDO_GREY (1)");
    EXPECT(mt_texture_map_statistics(texture, MT_MAP_HEIGHT_MM, NULL), MT_STATUS_NULL_ARGUMENT,
           "`out_stats` is NULL");

    char folder[4096];
    snprintf(folder, sizeof folder, "%s/outputs", scratch_dir);
    mt_export_options export_options = mt_export_options_default();
    export_options.normal_convention = 4;
    EXPECT(mt_write_outputs(reconstruction, folder, &export_options), MT_STATUS_INVALID_ARGUMENT,
           "`options.normal_convention` is 4");
    export_options = mt_export_options_default();
    export_options.mesh.step = 8;
    export_options.mesh.max_error_um = 0.0;
    EXPECT(mt_write_outputs(reconstruction, NULL, &export_options), MT_STATUS_NULL_ARGUMENT, "`folder` is NULL");
    CHECK(mt_write_outputs(reconstruction, folder, &export_options));
    EXPECT(mt_write_outputs(reconstruction, folder, &export_options), MT_STATUS_OUTPUT_EXISTS, "already exists");
    export_options.replace = 255;
    EXPECT(mt_write_outputs(reconstruction, folder, &export_options), MT_STATUS_INVALID_ARGUMENT,
           "`options.replace` is 255: expected 0 (no) or 1 (yes)");
    export_options.replace = 1;
    export_options.mesh_ply = 2;
    EXPECT(mt_write_outputs(reconstruction, folder, &export_options), MT_STATUS_INVALID_ARGUMENT,
           "`options.mesh_ply` is 2: expected 0 (no) or 1 (yes)");
    export_options.mesh_ply = 1;
    export_options.outputs = "maps,fbx";
    EXPECT(mt_write_outputs(reconstruction, folder, &export_options), MT_STATUS_INVALID_ARGUMENT,
           "`options.outputs` `fbx` in `maps,fbx`: expected output files");
    export_options.outputs = NULL;
    CHECK(mt_write_outputs(reconstruction, folder, &export_options));
    free(buffer);
    bad_analyses(texture, scratch_dir);
    mt_reconstruction_free(reconstruction);
}

/* Memory captures of 4 × 4 grey images. */
static void bad_memory_images(void) {
    static const uint8_t pixels[4][16] = {{10}, {20}, {30}, {40}};
    mt_image images[4];
    for (int k = 0; k < 4; ++k) {
        images[k] = (mt_image){.pixels = pixels[k], .width = 4, .height = 4, .stride_bytes = 4,
                               .pixel_type = MT_PIXEL_TYPE_U8, .channels = 1};
    }
    const double directions[12] = {0.5, 0, 0.8660254037844386, 0, 0.5, 0.8660254037844386,
                                   -0.5, 0, 0.8660254037844386, 0, -0.5, 0.8660254037844386};
    const mt_capture_desc good = {.images = images, .image_count = 4, .dark = NULL,
                                  .pixel_size_mm = 0.01, .encoding = MT_ENCODING_LINEAR,
                                  .lights = {.model = MT_LIGHT_MODEL_DISTANT, .directions = directions}};
    mt_capture *capture = UNTOUCHED;
    mt_capture_desc desc = good;
    desc.pixel_size_mm = -1.0;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_MANIFEST,
           "field `pixel_size_mm`: expected a positive number in mm (at most 1000), found -1.0");
    desc = good;
    desc.encoding = MT_ENCODING_FROM_CAPTURE;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_INVALID_ARGUMENT,
           "`desc.encoding` is 0: expected MT_ENCODING_SRGB (1) or MT_ENCODING_LINEAR (2)");
    desc = good;
    desc.lights.model = 5;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_INVALID_ARGUMENT, "`desc.lights.model` is 5");
    desc = good;
    desc.lights.directions = NULL;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_NULL_ARGUMENT, "`desc.lights.directions` is NULL");
    desc = good;
    desc.image_count = 2;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_DEGENERATE_LIGHTS,
           "2 light(s) given; photometric stereo needs at least 3");
    desc = good;
    desc.lights.model = MT_LIGHT_MODEL_RING;
    desc.lights.ring = (mt_ring){.count = 8, .radius_mm = 10, .height_mm = 20, .first_azimuth_deg = 0};
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_MANIFEST,
           "field `ring.images`: expected an array of 8 image file names (one per LED)");
    desc.lights.ring.count = 4;
    desc.lights.ring.radius_mm = 0.0;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_MANIFEST, "field `ring.radius_mm`");
    desc = good;
    desc.images = NULL;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_NULL_ARGUMENT, "`desc.images` is NULL");

    mt_image bad[4];
    memcpy(bad, images, sizeof bad);
    desc = good;
    desc.images = bad;
    bad[2].pixel_type = 9;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_INVALID_ARGUMENT,
           "`desc.images[2].pixel_type` is 9: expected MT_PIXEL_TYPE_U8 (0) or MT_PIXEL_TYPE_U16 (1) or MT_PIXEL_TYPE_F32 (2)");
    memcpy(bad, images, sizeof bad);
    bad[1].stride_bytes = 3;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_INVALID_ARGUMENT,
           "`desc.images[1].stride_bytes` is 3: a row of 4 pixels × 1 channel(s) × 1 byte(s) needs at least 4");
    memcpy(bad, images, sizeof bad);
    bad[0].pixels = NULL;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_NULL_ARGUMENT, "`desc.images[0].pixels` is NULL");
    /* Float samples far outside 0..1 are not linear intensities: refused where they enter. */
    float huge[16];
    for (int i = 0; i < 16; i++) {
        huge[i] = 1e30f;
    }
    memcpy(bad, images, sizeof bad);
    bad[1] = (mt_image){.pixels = huge, .width = 4, .height = 4, .stride_bytes = 16, .channels = 1,
                        .pixel_type = MT_PIXEL_TYPE_F32};
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_IMAGE, "not a linear intensity");
    memcpy(bad, images, sizeof bad);
    bad[3].channels = 2;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_INVALID_ARGUMENT,
           "`desc.images[3].channels` is 2: expected 1 (grey) or 3 (RGB)");
    memcpy(bad, images, sizeof bad);
    bad[3].width = 3;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_IMAGE,
           "images[3]: is 3×4 pixels, but images[0] is 4×4");
    memcpy(bad, images, sizeof bad);
    bad[1].width = SIZE_MAX / 2;
    bad[1].stride_bytes = SIZE_MAX;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_INVALID_ARGUMENT, "overflow the address space");
    EXPECT_TRUE(capture == UNTOUCHED);

    /* The good description works, and its handle reports the sizes. */
    CHECK(mt_capture_from_memory(&good, &capture));
    mt_capture_info info;
    CHECK(mt_capture_get_info(capture, &info));
    EXPECT_TRUE(info.width == 4 && info.height == 4 && info.image_count == 4 && info.pixel_size_mm == 0.01);
    /* Four grey 8-bit images of 16 pixels. */
    EXPECT_TRUE(info.memory_bytes == 4 * 16);
    mt_capture_free(capture);
}

/* Captures that try to make the library read outside their folder, block it, or exhaust it
 * (prepared by tests/ffi.rs under UNSAFE_DIR). */
static void unsafe_captures(const char *capture_dir, const char *unsafe_dir) {
    mt_capture *capture = UNTOUCHED;
    char folder[4096];
    snprintf(folder, sizeof folder, "%s/escape", unsafe_dir);
    EXPECT(mt_capture_open(folder, &capture), MT_STATUS_MANIFEST,
           "field `ring.images[0]`: expected the name of an image file in the capture folder");
    snprintf(folder, sizeof folder, "%s/linked", unsafe_dir);
    EXPECT(mt_capture_open(folder, &capture), MT_STATUS_IMAGE, "outside the capture folder");
    snprintf(folder, sizeof folder, "%s/fifo", unsafe_dir);
    EXPECT(mt_capture_open(folder, &capture), MT_STATUS_IMAGE, "led_5.png: (field `ring.images[5]`) is not a regular file");
    EXPECT(mt_capture_open_limited(capture_dir, NULL, 5, &capture), MT_STATUS_BUDGET,
           "would decode to 8 MiB, more than the decode budget of 5 MiB");
    EXPECT(mt_capture_open_limited(capture_dir, NULL, 0, &capture), MT_STATUS_INVALID_ARGUMENT,
           "`max_decoded_mib` is 0");
    EXPECT_TRUE(capture == UNTOUCHED);
    CHECK(mt_capture_open_limited(capture_dir, NULL, 8, &capture));
    mt_capture_free(capture);
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s CAPTURE_DIR CORRUPT_CAPTURE_DIR SCRATCH_DIR UNSAFE_DIR\n", argv[0]);
        return 2;
    }
    last_error_rules();
    null_handles_and_out_pointers(argv[1]);
    bad_folders(argv[2]);
    unsafe_captures(argv[1], argv[4]);
    bad_options_and_buffers(argv[1], argv[3]);
    bad_memory_images();
    printf("misuse: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
