/* The three calibrations through the C API — chrome-ball lights, LED positions, flat field —
 * writing the files the harness compares with the Rust API's and with the rendered device, and
 * every misuse: the right status and message, and no file written or changed by a failed call.
 *
 * usage: calibrate SCRATCH_DIR DISTANT_BALL BALL_0 BALL_1 BALL_2 BALL_3 WHITE_DIR
 * SCRATCH_DIR holds the empty folders lights/ and ring/. Writes lights/calibration.json and
 * lights/profile.json (DISTANT_BALL's lights, 0.03 mm/px, linear), DISTANT_BALL/calibration.json
 * (the default place), ring/profile.json and ring/calibration.json (the four balls, 6 mm,
 * 0.03 mm/px, sRGB, dark frame dark.png), flat.json (ring/profile.json with the flat field of
 * WHITE_DIR) and inplace.json (a copy of ring/profile.json given its flat field in place). */
#include <string.h>

#include "expect.h"

/* The bytes of `path` (NUL-terminated, length in *length), or NULL when it cannot be read. */
static char *read_file(const char *path, size_t *length) {
    FILE *file = fopen(path, "rb");
    if (file == NULL) {
        return NULL;
    }
    size_t capacity = 1 << 16, used = 0, got;
    char *bytes = checked_malloc(capacity + 1);
    while ((got = fread(bytes + used, 1, capacity - used, file)) > 0) {
        used += got;
        if (used == capacity) {
            capacity *= 2;
            char *grown = realloc(bytes, capacity + 1);
            if (grown == NULL) {
                fprintf(stderr, "out of memory\n");
                exit(2);
            }
            bytes = grown;
        }
    }
    fclose(file);
    bytes[used] = '\0';
    *length = used;
    return bytes;
}

static int exists(const char *path) {
    FILE *file = fopen(path, "rb");
    if (file != NULL) {
        fclose(file);
    }
    return file != NULL;
}

/* Whether `path` still holds exactly `before` (of `length` bytes). */
static int unchanged(const char *path, const char *before, size_t length) {
    size_t now_length = 0;
    char *now = read_file(path, &now_length);
    int same = now != NULL && now_length == length && memcmp(now, before, length) == 0;
    free(now);
    return same;
}

static void copy_file(const char *from, const char *to) {
    size_t length = 0;
    char *bytes = read_file(from, &length);
    FILE *file = fopen(to, "wb");
    if (bytes == NULL || file == NULL || fwrite(bytes, 1, length, file) != length || fclose(file) != 0) {
        fprintf(stderr, "cannot copy %s to %s\n", from, to);
        exit(2);
    }
    free(bytes);
}

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: %s SCRATCH_DIR DISTANT_BALL BALL_0 BALL_1 BALL_2 BALL_3 WHITE_DIR\n", argv[0]);
        return 2;
    }
    const char *scratch = argv[1], *distant = argv[2], *white = argv[7];
    const char *const balls[4] = {argv[3], argv[4], argv[5], argv[6]};
    char path[4096], profile[4096], calibration[4096], flat[4096], inplace[4096];

    /* Distant lights, with a profile of them. */
    mt_device_description linear = mt_device_description_default();
    EXPECT_TRUE(linear.pixel_size_mm == 0.0 && linear.encoding == MT_ENCODING_SRGB && linear.dark == NULL);
    linear.pixel_size_mm = 0.03;
    linear.encoding = MT_ENCODING_LINEAR;
    snprintf(calibration, sizeof calibration, "%s/lights/calibration.json", scratch);
    snprintf(profile, sizeof profile, "%s/lights/profile.json", scratch);
    CHECK(mt_calibrate_lights(distant, NULL, calibration, profile, &linear, 0));
    /* Without an output named: calibration.json in the ball's folder, no profile. */
    CHECK(mt_calibrate_lights(distant, NULL, NULL, NULL, NULL, 0));

    /* Refusals: before any work, and nothing written or changed. */
    size_t length = 0;
    char *before = read_file(calibration, &length);
    EXPECT_TRUE(before != NULL);
    EXPECT(mt_calibrate_lights(distant, NULL, calibration, NULL, NULL, 0), MT_STATUS_OUTPUT_EXISTS,
           "lights/calibration.json: already exists");
    EXPECT_TRUE(unchanged(calibration, before, length));
    CHECK(mt_calibrate_lights(distant, NULL, calibration, NULL, NULL, 1));
    EXPECT_TRUE(unchanged(calibration, before, length));
    free(before);
    snprintf(path, sizeof path, "%s/never.json", scratch);
    EXPECT(mt_calibrate_lights(NULL, NULL, path, NULL, NULL, 0), MT_STATUS_NULL_ARGUMENT, "`sphere_folder` is NULL");
    EXPECT(mt_calibrate_lights(distant, NULL, NULL, path, NULL, 0), MT_STATUS_NULL_ARGUMENT, "`device` is NULL");
    mt_device_description device = linear;
    device.encoding = MT_ENCODING_FROM_CAPTURE;
    EXPECT(mt_calibrate_lights(distant, NULL, NULL, path, &device, 0), MT_STATUS_INVALID_ARGUMENT,
           "`device.encoding` is 0: expected MT_ENCODING_SRGB (1) or MT_ENCODING_LINEAR (2)");
    device = mt_device_description_default();
    EXPECT(mt_calibrate_lights(distant, NULL, path, path, &device, 0), MT_STATUS_PARAMETER,
           "invalid pixel_size_mm: 0 mm; must be > 0");
    device = linear;
    device.dark = "../dark.png";
    EXPECT(mt_calibrate_lights(distant, NULL, path, path, &device, 0), MT_STATUS_MANIFEST, "field `dark`");
    EXPECT(mt_calibrate_lights(distant, NULL, path, NULL, NULL, 2), MT_STATUS_INVALID_ARGUMENT,
           "`replace` is 2: expected 0 (no) or 1 (yes)");
    EXPECT(mt_calibrate_lights("/nonexistent/chrome-ball", NULL, path, NULL, NULL, 0), MT_STATUS_IO,
           "/nonexistent/chrome-ball");
    EXPECT_TRUE(!exists(path));
    snprintf(path, sizeof path, "%s/missing/calibration.json", scratch);
    EXPECT(mt_calibrate_lights(distant, NULL, path, NULL, NULL, 0), MT_STATUS_IO, "missing/calibration.json");

    /* LED positions from four balls; the details beside the profile. */
    mt_device_description ring_device = mt_device_description_default();
    ring_device.pixel_size_mm = 0.03;
    ring_device.dark = "dark.png";
    snprintf(profile, sizeof profile, "%s/ring/profile.json", scratch);
    CHECK(mt_calibrate_ring(balls, 4, 6.0, profile, &ring_device, NULL, 0));
    snprintf(path, sizeof path, "%s/wrong.json", scratch);
    EXPECT(mt_calibrate_ring(balls, 1, 6.0, path, &ring_device, NULL, 0), MT_STATUS_PARAMETER,
           "1 given: triangulating the LEDs needs the ball at 2 or more places");
    EXPECT(mt_calibrate_ring(NULL, 4, 6.0, path, &ring_device, NULL, 0), MT_STATUS_NULL_ARGUMENT,
           "`sphere_folders` is NULL (with `sphere_folder_count` 4)");
    const char *const gap[2] = {balls[0], NULL};
    EXPECT(mt_calibrate_ring(gap, 2, 6.0, path, &ring_device, NULL, 0), MT_STATUS_NULL_ARGUMENT,
           "`sphere_folders[1]` is NULL");
    EXPECT(mt_calibrate_ring(balls, 4, 6.0, NULL, &ring_device, NULL, 0), MT_STATUS_NULL_ARGUMENT,
           "`out_profile` is NULL");
    EXPECT(mt_calibrate_ring(balls, 4, 6.0, path, NULL, NULL, 0), MT_STATUS_NULL_ARGUMENT, "`device` is NULL");
    EXPECT(mt_calibrate_ring(balls, 2, 8.0, path, &ring_device, NULL, 0), MT_STATUS_PARAMETER,
           "not the stated 8 mm: check the pixel size and the ball");
    EXPECT(mt_calibrate_ring(balls, 4, 6.0, profile, &ring_device, NULL, 0), MT_STATUS_OUTPUT_EXISTS,
           "ring/profile.json: already exists");
    EXPECT_TRUE(!exists(path));

    /* The flat field into a new profile, then in place into a copy. */
    snprintf(flat, sizeof flat, "%s/flat.json", scratch);
    snprintf(inplace, sizeof inplace, "%s/inplace.json", scratch);
    CHECK(mt_calibrate_flat(white, profile, MT_FLAT_FIELD_DEFAULT_DEGREE, flat, 0, 0));
    copy_file(profile, inplace);
    before = read_file(inplace, &length);
    EXPECT(mt_calibrate_flat(white, inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, flat, 1, 0), MT_STATUS_INVALID_ARGUMENT,
           "`out_profile` is given and `in_place` is 1");
    EXPECT(mt_calibrate_flat(white, inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, NULL, 0, 0), MT_STATUS_INVALID_ARGUMENT,
           "`out_profile` is NULL and `in_place` is 0");
    EXPECT(mt_calibrate_flat(white, inplace, 9, NULL, 1, 0), MT_STATUS_PARAMETER,
           "invalid flat-field degree: 9 given; 0..=8 is accepted");
    EXPECT(mt_calibrate_flat(white, inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, flat, 0, 0), MT_STATUS_OUTPUT_EXISTS,
           "flat.json: already exists");
    EXPECT(mt_calibrate_flat(NULL, inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, NULL, 1, 0), MT_STATUS_NULL_ARGUMENT,
           "`white_folder` is NULL");
    EXPECT(mt_calibrate_flat(white, inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, NULL, 3, 0), MT_STATUS_INVALID_ARGUMENT,
           "`in_place` is 3: expected 0 (no) or 1 (yes)");
    /* A folder without the profile's dark frame: the image is named, the profile not rewritten. */
    EXPECT(mt_calibrate_flat(balls[0], inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, NULL, 1, 0), MT_STATUS_IMAGE,
           "ball_0/dark.png: (field `dark`) cannot be read");
    EXPECT_TRUE(unchanged(inplace, before, length));
    free(before);
    CHECK(mt_calibrate_flat(white, inplace, MT_FLAT_FIELD_DEFAULT_DEGREE, NULL, 1, 0));

    printf("calibrate: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
