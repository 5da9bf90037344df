/* A texture's measured reflectance through the C API: reconstructs a capture folder with the
 * reflectance fit, writes its roughness, specular F₀, confidence and albedo (base colour) maps
 * (float32, rows top first) for the harness to compare with the Rust API's, and prints its
 * sizes and which maps it has. Then what a reconstruction without the fit, a bad flag, a bad
 * map and a short buffer get.
 *
 * Printed: `maps\tWIDTH\tHEIGHT\tHAS_MAPS\tHAS_CONFIDENCE`.
 *
 * usage: reflectance CAPTURE_DIR OUT_DIR */
#include "expect.h"

static void copy_map(const mt_texture *texture, mt_reflectance_map map, size_t count, const char *out_dir,
                     const char *what) {
    float *values = checked_malloc(count * sizeof *values);
    CHECK(mt_texture_copy_reflectance(texture, map, values, count));
    write_raw(out_dir, "reflectance", what, values, count * sizeof *values);
    EXPECT(mt_texture_copy_reflectance(texture, map, values, count - 1), MT_STATUS_BUFFER_TOO_SMALL, "needs");
    free(values);
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s CAPTURE_DIR OUT_DIR\n", argv[0]);
        return 2;
    }
    mt_capture *capture = NULL;
    CHECK(mt_capture_open(argv[1], &capture));
    mt_reconstruct_options options = mt_reconstruct_options_default();
    EXPECT_TRUE(options.reflectance == 0);
    options.reflectance = 1;
    mt_reconstruction *fitted = NULL;
    CHECK(mt_reconstruct(capture, &options, NULL, NULL, NULL, &fitted));
    const mt_texture *texture = mt_reconstruction_texture(fitted);
    mt_texture_info info;
    CHECK(mt_texture_get_info(texture, &info));
    mt_reflectance_info maps;
    CHECK(mt_texture_reflectance_info(texture, &maps));
    printf("maps\t%zu\t%zu\t%u\t%u\n", info.width, info.height, (unsigned)maps.has_maps,
           (unsigned)maps.has_confidence);
    size_t count = info.width * info.height;
    copy_map(texture, MT_REFLECTANCE_MAP_ROUGHNESS, count, argv[2], "roughness");
    copy_map(texture, MT_REFLECTANCE_MAP_SPECULAR, count, argv[2], "specular");
    copy_map(texture, MT_REFLECTANCE_MAP_CONFIDENCE, count, argv[2], "confidence");
    float *albedo = checked_malloc(3 * count * sizeof *albedo);
    CHECK(mt_texture_copy_albedo(texture, albedo, 3 * count));
    write_raw(argv[2], "reflectance", "albedo", albedo, 3 * count * sizeof *albedo);
    EXPECT(mt_texture_copy_reflectance(texture, 3, albedo, count), MT_STATUS_INVALID_ARGUMENT,
           "MT_REFLECTANCE_MAP_CONFIDENCE");
    EXPECT(mt_texture_copy_reflectance(texture, MT_REFLECTANCE_MAP_ROUGHNESS, NULL, count),
           MT_STATUS_NULL_ARGUMENT, "`buffer` is NULL");
    EXPECT(mt_texture_copy_reflectance(NULL, MT_REFLECTANCE_MAP_ROUGHNESS, albedo, count),
           MT_STATUS_NULL_ARGUMENT, "`texture` is NULL");
    EXPECT(mt_texture_reflectance_info(texture, NULL), MT_STATUS_NULL_ARGUMENT, "`out_info` is NULL");

    /* Without the fit: no maps, and a copy names what is missing. */
    options.reflectance = 0;
    mt_reconstruction *plain = NULL;
    CHECK(mt_reconstruct(capture, &options, NULL, NULL, NULL, &plain));
    const mt_texture *matte = mt_reconstruction_texture(plain);
    CHECK(mt_texture_reflectance_info(matte, &maps));
    EXPECT_TRUE(maps.has_maps == 0 && maps.has_confidence == 0);
    EXPECT(mt_texture_copy_reflectance(matte, MT_REFLECTANCE_MAP_ROUGHNESS, albedo, count),
           MT_STATUS_INVALID_ARGUMENT, "`texture` has no reflectance map");
    free(albedo);

    /* A flag is 0 or 1. */
    options.reflectance = 2;
    mt_reconstruction *never = NULL;
    EXPECT(mt_reconstruct(capture, &options, NULL, NULL, NULL, &never), MT_STATUS_INVALID_ARGUMENT,
           "options.reflectance");
    EXPECT_TRUE(never == NULL);

    mt_reconstruction_free(plain);
    mt_reconstruction_free(fitted);
    mt_capture_free(capture);
    printf("reflectance: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
