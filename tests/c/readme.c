/* Reconstruct a capture folder through the C API and print its height range and roughness. */
#include <stdio.h>
#include <stdlib.h>

#include "microtexture.h"

/* On failure: print the library's message (it names the file, field or argument) and exit. */
static void check(mt_status status) {
    if (status == MT_STATUS_OK) return;
    char *message = malloc(mt_last_error_length());
    if (message != NULL && mt_last_error(message, mt_last_error_length()) == MT_STATUS_OK)
        fprintf(stderr, "error %u: %s\n", (unsigned)status, message);
    exit(1);
}

int main(int argc, char **argv) {
    const char *folder = argc > 1 ? argv[1] : "samples/twill";
    mt_capture *capture = NULL;
    check(mt_capture_open(folder, &capture)); /* capture.json and one image per LED */
    mt_reconstruct_options options = mt_reconstruct_options_default();
    mt_reconstruction *scan = NULL;
    check(mt_reconstruct(capture, &options, NULL, NULL, NULL, &scan));
    const mt_texture *texture = mt_reconstruction_texture(scan); /* borrowed: never freed */
    mt_texture_info info;
    check(mt_texture_get_info(texture, &info));
    mt_analysis_options analysis_options = mt_analysis_options_default();
    mt_analysis analysis;
    check(mt_analyze(texture, &analysis_options, &analysis)); /* ISO 25178, plane removed */
    printf("%zu×%zu px at %g mm/px, height %.4f to %.4f mm\nSa %.2f µm, Sq %.2f µm, Sdq %.3f\n",
           info.width, info.height, info.pixel_size_mm, info.height_min_mm, info.height_max_mm,
           analysis.sa_um, analysis.sq_um, analysis.sdq);
    mt_reconstruction_free(scan);
    mt_capture_free(capture);
    return 0;
}
