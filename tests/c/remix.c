/* Remixes a texture folder through the C API: opens it, downsamples it (a preview at four times the
 * pixel size, which also keeps this program quick under memcheck), then tiles, grows by each
 * method, blends and matches the preview. Writes each result's height as raw f32 (for the harness
 * to compare with the Rust API bit for bit), prints sizes, the tile's periods, the blend's method
 * and a match's achieved Sq, writes one result as a texture folder, and checks every misuse.
 *
 * usage: remix TEXTURE_DIR OUT_DIR */
#include <math.h>

#include "expect.h"

static void write_height(const mt_texture *texture, const char *out_dir, const char *tag) {
    mt_texture_info info;
    CHECK(mt_texture_get_info(texture, &info));
    size_t pixels = info.width * info.height;
    float *height = checked_malloc(pixels * sizeof(float));
    CHECK(mt_texture_copy_height_mm(texture, height, pixels));
    char path[4096];
    snprintf(path, sizeof path, "%s/%s_height.f32", out_dir, tag);
    FILE *file = fopen(path, "wb");
    if (file == NULL || fwrite(height, sizeof(float), pixels, file) != pixels || fclose(file) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        exit(2);
    }
    free(height);
    printf("%s size %zu %zu pixel_size_mm %.17g\n", tag, info.width, info.height, info.pixel_size_mm);
}

static void misuse(const mt_texture *source) {
    mt_texture *never = NULL;
    mt_tile_options tile = mt_tile_options_default();
    tile.whole_periods = 2;
    EXPECT(mt_remix_tile(source, &tile, &never, NULL), MT_STATUS_INVALID_ARGUMENT,
           "`options.whole_periods` is 2");
    tile = mt_tile_options_default();
    EXPECT(mt_remix_tile(NULL, &tile, &never, NULL), MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    EXPECT(mt_remix_tile(source, NULL, &never, NULL), MT_STATUS_NULL_ARGUMENT, "`options` is NULL");
    EXPECT(mt_remix_tile(source, &tile, NULL, NULL), MT_STATUS_NULL_ARGUMENT, "`out_texture` is NULL");

    mt_grow_options grow = mt_grow_options_default();
    grow.width_mm = 0.05;
    EXPECT(mt_remix_grow(source, &grow, &never), MT_STATUS_PARAMETER,
           "`options.width_mm` × `options.height_mm`: 0.05×20 mm is under 8 pixels");
    grow = mt_grow_options_default();
    grow.method = 7;
    EXPECT(mt_remix_grow(source, &grow, &never), MT_STATUS_INVALID_ARGUMENT,
           "`options.method` is 7: expected MT_GROW_METHOD_RANDOM_PHASE (0)");
    grow = mt_grow_options_default();
    EXPECT_TRUE(grow.method == MT_GROW_METHOD_AUTO);
    grow.method = MT_GROW_METHOD_RANDOM_PHASE;
    grow.patch_mm = 1.0;
    EXPECT(mt_remix_grow(source, &grow, &never), MT_STATUS_PARAMETER, "`options.patch_mm`: random-phase");
    grow.method = MT_GROW_METHOD_BY_EXAMPLE;
    grow.patch_mm = -1.0;
    EXPECT(mt_remix_grow(source, &grow, &never), MT_STATUS_PARAMETER, "`options.patch_mm`: -1 mm");
    grow.patch_mm = 100.0;
    EXPECT(mt_remix_grow(source, &grow, &never), MT_STATUS_PARAMETER, "`options.patch_mm`: 100 mm");

    mt_blend_options blend = mt_blend_options_default();
    mt_attractor attractor = {0.0, 0.0, 1.0};
    blend.mask = "/nonexistent/mask.png";
    blend.attractors = &attractor;
    blend.attractor_count = 1;
    EXPECT(mt_remix_blend(source, source, &blend, &never, NULL), MT_STATUS_INVALID_ARGUMENT,
           "`options.mask` and `options.attractors` are both given");
    blend.attractors = NULL;
    EXPECT(mt_remix_blend(source, source, &blend, &never, NULL), MT_STATUS_NULL_ARGUMENT,
           "`options.attractors` is NULL");
    blend.attractor_count = 0;
    EXPECT(mt_remix_blend(source, source, &blend, &never, NULL), MT_STATUS_PARAMETER,
           "`options.mask`: /nonexistent/mask.png");
    blend = mt_blend_options_default();
    attractor.radius_mm = -1.0;
    blend.attractors = &attractor;
    blend.attractor_count = 1;
    EXPECT(mt_remix_blend(source, source, &blend, &never, NULL), MT_STATUS_PARAMETER,
           "`options.attractors`: radius -1 mm");
    blend = mt_blend_options_default();
    blend.t = 1.5;
    EXPECT(mt_remix_blend(source, source, &blend, &never, NULL), MT_STATUS_PARAMETER, "`options.t`");
    blend = mt_blend_options_default();
    blend.method = 3;
    EXPECT(mt_remix_blend(source, source, &blend, &never, NULL), MT_STATUS_INVALID_ARGUMENT,
           "`options.method` is 3");
    EXPECT(mt_remix_blend(source, NULL, &blend, &never, NULL), MT_STATUS_NULL_ARGUMENT, "`b` is NULL");

    mt_match_targets targets = mt_match_targets_default();
    targets.scale = -1.0;
    EXPECT(mt_remix_match(source, &targets, &never), MT_STATUS_PARAMETER, "`targets.scale`: -1");
    EXPECT(mt_remix_match(source, NULL, &never), MT_STATUS_NULL_ARGUMENT, "`targets` is NULL");
    EXPECT_TRUE(never == NULL);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s TEXTURE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    const char *out_dir = argv[2];
    mt_texture *opened = NULL;
    CHECK(mt_texture_open(argv[1], &opened));
    mt_texture *source = NULL;
    CHECK(mt_texture_downsample(opened, 4, &source));
    mt_texture_free(opened);
    write_height(source, out_dir, "source");

    mt_tile_options tile_options = mt_tile_options_default();
    tile_options.whole_periods = 1;
    mt_texture *tile = NULL;
    mt_tile_periods periods;
    CHECK(mt_remix_tile(source, &tile_options, &tile, &periods));
    printf("periods x_mm %.17g y_mm %.17g\n", periods.x_mm, periods.y_mm);
    write_height(tile, out_dir, "tile");

    const char *methods[] = {"random_phase", "quilting", "by_example"};
    for (uint32_t method = 0; method < 3; ++method) {
        mt_grow_options grow = mt_grow_options_default();
        grow.width_mm = 7.5;
        grow.height_mm = 6.0;
        grow.method = method;
        grow.seed = 7;
        mt_texture *grown = NULL;
        CHECK(mt_remix_grow(source, &grow, &grown));
        write_height(grown, out_dir, methods[method]);
        mt_texture_free(grown);
    }

    mt_blend_options blend = mt_blend_options_default();
    blend.t = 0.3;
    blend.seed = 3;
    mt_texture *blended = NULL;
    uint32_t used = 99;
    CHECK(mt_remix_blend(source, tile, &blend, &blended, &used));
    printf("blended_by %u\n", (unsigned)used);
    write_height(blended, out_dir, "blend");
    mt_texture_free(blended);
    mt_attractor attractors[2] = {{-1.0, 0.5, 1.5}, {2.0, -1.0, 1.0}};
    blend = mt_blend_options_default();
    blend.attractors = attractors;
    blend.attractor_count = 2;
    blend.method = MT_BLEND_METHOD_HISTOGRAM;
    CHECK(mt_remix_blend(source, tile, &blend, &blended, NULL));
    write_height(blended, out_dir, "attracted");
    mt_texture_free(blended);

    mt_match_targets targets = mt_match_targets_default();
    targets.sq_um = 5.0;
    targets.ssk = -0.3;
    mt_texture *matched = NULL;
    CHECK(mt_remix_match(source, &targets, &matched));
    write_height(matched, out_dir, "match");
    mt_analysis_options analysis_options = mt_analysis_options_default();
    mt_analysis analysis;
    CHECK(mt_analyze(matched, &analysis_options, &analysis));
    printf("achieved sq_um %.17g ssk %.17g\n", analysis.sq_um, analysis.ssk);

    char folder[4096];
    snprintf(folder, sizeof folder, "%s/matched", out_dir);
    mt_export_options export_options = mt_export_options_default();
    export_options.mesh_obj = 0;
    export_options.mesh_ply = 0;
    CHECK(mt_texture_write(matched, folder, &export_options));
    EXPECT(mt_texture_write(matched, folder, &export_options), MT_STATUS_OUTPUT_EXISTS, "already exists");
    mt_texture_free(matched);

    misuse(source);
    mt_texture_free(tile);
    mt_texture_free(source);
    printf("remix: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
