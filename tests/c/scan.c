/* Scanning through the C API against simulated devices: a scan that must reconstruct the
 * surface, then every device fault and bad option, each with the right status and message.
 *
 * usage: scan PROFILE SCRATCH_DIR
 * Writes SCRATCH_DIR/normals.f32 (the reconstructed normals of the good scan); the fault scans
 * go to SCRATCH_DIR/fault_N, which must not exist afterwards (checked by the harness). */
#include <stdint.h>

#include "expect.h"

static mt_scan_options simulated(void) {
    mt_scan_options options = mt_scan_options_default();
    options.simulate_surface = "twill";
    options.simulated_width = 160;
    options.simulated_height = 120;
    return options;
}

struct cancel_after {
    int calls, limit;
    int32_t flag;
};

static void count_and_cancel(void *user_data, double fraction, const char *stage) {
    (void)fraction;
    (void)stage;
    struct cancel_after *state = user_data;
    if (++state->calls == state->limit) {
        state->flag = 1;
    }
}

static mt_status faulty_scan(const char *profile, const char *scratch, int n, mt_scan_options options) {
    char folder[4096];
    snprintf(folder, sizeof folder, "%s/fault_%d", scratch, n);
    mt_capture *capture = NULL;
    mt_status status = mt_scan(profile, folder, &options, NULL, NULL, NULL, &capture);
    if (status == MT_STATUS_OK) {
        mt_capture_free(capture); /* (a success is itself the failure the caller reports) */
    }
    return status;
}

int main(int argc, char **argv) {
    if (argc != 3 && argc != 5) {
        fprintf(stderr, "usage: %s PROFILE SCRATCH_DIR [WIDTH HEIGHT]\n"
                        "  with WIDTH HEIGHT: only the scan and its normals, at that size\n",
                argv[0]);
        return 2;
    }
    const char *profile = argv[1], *scratch = argv[2];

    char folder[4096];
    snprintf(folder, sizeof folder, "%s/scan", scratch);
    mt_scan_options options = simulated();
    if (argc == 5) {
        options.simulated_width = (uint32_t)strtoul(argv[3], NULL, 10);
        options.simulated_height = (uint32_t)strtoul(argv[4], NULL, 10);
    }
    struct cancel_after never = {0, -1, 0};
    mt_capture *capture = NULL;
    CHECK(mt_scan(profile, folder, &options, count_and_cancel, &never, &never.flag, &capture));
    mt_capture_info info;
    CHECK(mt_capture_get_info(capture, &info));
    printf("scan %zu %zu images %zu progress_calls %d\n", info.width, info.height,
           info.image_count, never.calls);
    mt_reconstruct_options reconstruct = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = NULL;
    CHECK(mt_reconstruct(capture, &reconstruct, NULL, NULL, NULL, &reconstruction));
    mt_capture_free(capture);
    size_t count = info.width * info.height * 3;
    float *normals = checked_malloc(count * sizeof *normals);
    CHECK(mt_texture_copy_normals(mt_reconstruction_texture(reconstruction), normals, count));
    mt_reconstruction_free(reconstruction);
    char path[4096];
    snprintf(path, sizeof path, "%s/normals.f32", scratch);
    FILE *file = fopen(path, "wb");
    if (file == NULL || fwrite(normals, sizeof *normals, count, file) != count || fclose(file) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        return 2;
    }
    free(normals);
    if (argc == 5) {
        return 0;
    }

    /* A second scan into the same folder needs `replace`. */
    EXPECT(mt_scan(profile, folder, &options, NULL, NULL, NULL, &capture), MT_STATUS_OUTPUT_EXISTS,
           "already exists");

    static const struct {
        uint32_t ring_fault, camera_fault, after;
        const char *fragment;
    } faults[] = {
        {MT_RING_FAULT_ERROR_ON_LED, MT_CAMERA_FAULT_NONE, 0, "ERR HARDWARE"},
        {MT_RING_FAULT_VANISH_AFTER, MT_CAMERA_FAULT_NONE, 5, "simulated ring"},
        {MT_RING_FAULT_FOREIGN, MT_CAMERA_FAULT_NONE, 0, "not the microtexture ring"},
        {MT_RING_FAULT_GARBLED, MT_CAMERA_FAULT_NONE, 0, "garbled"},
        {MT_RING_FAULT_NONE, MT_CAMERA_FAULT_TIMEOUT_AFTER, 6, "no frame"},
        {MT_RING_FAULT_NONE, MT_CAMERA_FAULT_RESOLUTION_CHANGE_AFTER, 6, "resolution changed"},
    };
    for (int n = 0; n < (int)(sizeof faults / sizeof faults[0]); ++n) {
        options = simulated();
        options.simulated_ring_fault = faults[n].ring_fault;
        options.simulated_camera_fault = faults[n].camera_fault;
        options.simulated_fault_after = faults[n].after;
        EXPECT(faulty_scan(profile, scratch, n + 1, options), MT_STATUS_DEVICE, faults[n].fragment);
    }

    options = simulated();
    struct cancel_after third = {0, 3, 0};
    snprintf(folder, sizeof folder, "%s/fault_7", scratch);
    capture = (mt_capture *)&third;
    EXPECT(mt_scan(profile, folder, &options, count_and_cancel, &third, &third.flag, &capture),
           MT_STATUS_CANCELLED, "cancelled");
    EXPECT_TRUE(capture == (mt_capture *)&third);

    options = simulated();
    options.brightness = 0;
    EXPECT(faulty_scan(profile, scratch, 8, options), MT_STATUS_INVALID_ARGUMENT,
           "`options.brightness` is 0");
    options = simulated();
    options.replace = 2;
    EXPECT(faulty_scan(profile, scratch, 8, options), MT_STATUS_INVALID_ARGUMENT,
           "`options.replace` is 2: expected 0 (no) or 1 (yes)");
    options = simulated();
    options.simulate_surface = "felt";
    EXPECT(faulty_scan(profile, scratch, 8, options), MT_STATUS_PARAMETER, "unknown surface `felt`");
    options = simulated();
    options.simulated_ring_fault = 9;
    EXPECT(faulty_scan(profile, scratch, 8, options), MT_STATUS_INVALID_ARGUMENT,
           "`options.simulated_ring_fault` is 9");
    options = simulated();
    options.average_frames = 0;
    EXPECT(faulty_scan(profile, scratch, 8, options), MT_STATUS_PARAMETER, "average_frames");
    options = mt_scan_options_default();
    options.ring_port = "/nonexistent/tty";
    EXPECT(faulty_scan(profile, scratch, 8, options), MT_STATUS_DEVICE, "cannot open the serial port");
    EXPECT(mt_scan(NULL, folder, &options, NULL, NULL, NULL, &capture), MT_STATUS_NULL_ARGUMENT,
           "`profile` is NULL");
    EXPECT(mt_scan(profile, folder, NULL, NULL, NULL, NULL, &capture), MT_STATUS_NULL_ARGUMENT,
           "`options` is NULL");
    EXPECT(mt_scan(profile, scratch, &options, NULL, NULL, NULL, NULL), MT_STATUS_NULL_ARGUMENT,
           "`out_capture` is NULL");
    /* A simulated size that cannot make a height field is a parameter error, before any LED. */
    options = simulated();
    options.simulated_width = 0;
    EXPECT(faulty_scan(profile, scratch, 9, options), MT_STATUS_PARAMETER, "invalid simulated size: 0×120");

    printf("scan-misuse: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
