/* A two-ring device (LEDs at two elevations) described through the C ABI: the capture folder
 * (capture.json `rings`), its images through the device profile, and the same images from memory with MT_LIGHT_MODEL_RINGS are
 * reconstructed, and their heights and normals written as raw floats for the harness to compare
 * with the Rust API; then the ring list's misuses.
 *
 * usage: rings CAPTURE_DIR PROFILE RAW_DIR OUT_DIR (PROFILE: a device profile of CAPTURE_DIR's images)
 * RAW_DIR holds desc.txt ("width height channels pixel_size_mm ring_count", then per ring
 * "count radius_mm height_mm first_azimuth_deg") and led_K.raw (8-bit sRGB samples, rows packed,
 * LEDs numbered ring after ring). */
#include "common.h"
#include "expect.h"

enum { MAX_RINGS = 8 };
#define UNTOUCHED ((void *)&checks)

/* Reconstructs `capture` (then freed) with the default options and writes its height and
 * normals as OUT_DIR/TAG_height.raw and TAG_normals.raw. */
static void reconstruct_and_write(mt_capture *capture, const char *out_dir, const char *tag) {
    mt_reconstruct_options options = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = NULL;
    CHECK(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction));
    mt_capture_free(capture);
    const mt_texture *texture = mt_reconstruction_texture(reconstruction);
    mt_texture_info info;
    CHECK(mt_texture_get_info(texture, &info));
    size_t pixels = info.width * info.height;
    float *values = checked_malloc(3 * pixels * sizeof(float));
    CHECK(mt_texture_copy_height_mm(texture, values, pixels));
    write_raw(out_dir, tag, "height", values, pixels * sizeof(float));
    CHECK(mt_texture_copy_normals(texture, values, 3 * pixels));
    write_raw(out_dir, tag, "normals", values, 3 * pixels * sizeof(float));
    free(values);
    mt_reconstruction_free(reconstruction);
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: rings CAPTURE_DIR PROFILE RAW_DIR OUT_DIR\n");
        return 2;
    }
    const char *capture_dir = argv[1], *profile = argv[2], *raw_dir = argv[3], *out_dir = argv[4];
    mt_capture *folder = NULL;
    CHECK(mt_capture_open(capture_dir, &folder));
    reconstruct_and_write(folder, out_dir, "folder");
    mt_capture *profiled = NULL;
    CHECK(mt_capture_open_with_profile(capture_dir, profile, &profiled));
    reconstruct_and_write(profiled, out_dir, "profile");

    char path[4096];
    snprintf(path, sizeof path, "%s/desc.txt", raw_dir);
    FILE *file = fopen(path, "r");
    size_t width, height, channels, ring_count, count = 0;
    double pixel_size_mm;
    mt_ring rings[MAX_RINGS];
    if (file == NULL ||
        fscanf(file, "%zu %zu %zu %lf %zu", &width, &height, &channels, &pixel_size_mm, &ring_count) != 5 ||
        ring_count > MAX_RINGS) {
        fprintf(stderr, "cannot read %s\n", path);
        return 2;
    }
    for (size_t r = 0; r < ring_count; ++r) {
        if (fscanf(file, "%zu %lf %lf %lf", &rings[r].count, &rings[r].radius_mm, &rings[r].height_mm,
                   &rings[r].first_azimuth_deg) != 4) {
            fprintf(stderr, "cannot read ring %zu of %s\n", r, path);
            return 2;
        }
        count += rings[r].count;
    }
    fclose(file);
    mt_image *images = read_raw_images(raw_dir, width, height, channels, count);
    mt_capture_desc desc = {.images = images, .image_count = count, .dark = NULL,
                            .pixel_size_mm = pixel_size_mm, .encoding = MT_ENCODING_SRGB,
                            .lights = {.model = MT_LIGHT_MODEL_RINGS, .rings = rings, .ring_count = ring_count}};
    mt_capture *memory = NULL;
    CHECK(mt_capture_from_memory(&desc, &memory));
    reconstruct_and_write(memory, out_dir, "memory");

    /* Misuse: no ring list, an empty one, counts that do not add up to the images. */
    mt_capture *capture = UNTOUCHED;
    desc.lights.rings = NULL;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_NULL_ARGUMENT, "`desc.lights.rings` is NULL");
    desc.lights.ring_count = 0;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_MANIFEST, "rings");
    desc.lights.rings = rings;
    desc.lights.ring_count = ring_count;
    rings[ring_count - 1].count -= 1;
    EXPECT(mt_capture_from_memory(&desc, &capture), MT_STATUS_MANIFEST, "one image per light");
    EXPECT_TRUE(capture == UNTOUCHED);
    free_raw_images(images, count);
    printf("rings: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
