/* One C function's memory estimate against the memory it adds to its process, for
 * `microtexture bench --memory`.
 *
 * Usage: memory FUNCTION CAPTURE_DIR TEXTURE_DIR SCRATCH_DIR
 * Prints "FUNCTION ESTIMATE_MIB PEAK_MIB": the estimate from the call's refusal under a budget
 * of 1 MiB (its message names the amount), and the rise of the process's peak resident memory
 * over its resident memory before the call (Linux: /proc/self/status, the peak reset through
 * /proc/self/clear_refs). The inputs are made before either call. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "microtexture.h"

static const char *message(void) {
    static char text[4096];
    if (mt_last_error(text, sizeof text) != MT_STATUS_OK) {
        return "";
    }
    return text;
}

static void check(mt_status status, const char *what) {
    if (status != MT_STATUS_OK) {
        fprintf(stderr, "%s failed (%u): %s\n", what, (unsigned)status, message());
        exit(2);
    }
}

static double status_mib(const char *key) {
    FILE *file = fopen("/proc/self/status", "r");
    char line[256];
    double kib = 0;
    while (file != NULL && fgets(line, sizeof line, file) != NULL) {
        if (strncmp(line, key, strlen(key)) == 0) {
            kib = atof(line + strlen(key));
        }
    }
    if (file != NULL) {
        fclose(file);
    }
    return kib / 1024.0;
}

static double before_mib;

static void start(void) {
    FILE *clear = fopen("/proc/self/clear_refs", "w");
    if (clear != NULL) {
        fputs("5", clear);
        fclose(clear);
    }
    before_mib = status_mib("VmRSS:");
}

static double peak(void) { return status_mib("VmHWM:") - before_mib; }

/* The MiB the last refusal named, or -1. */
static long needed(mt_status status) {
    const char *at = strstr(message(), "needs about ");
    if (status != MT_STATUS_BUDGET || at == NULL) {
        return -1;
    }
    return strtol(at + strlen("needs about "), NULL, 10);
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s FUNCTION CAPTURE_DIR TEXTURE_DIR SCRATCH_DIR\n", argv[0]);
        return 2;
    }
    const char *function = argv[1], *capture_dir = argv[2], *texture_dir = argv[3], *scratch = argv[4];
    char out[4096];
    snprintf(out, sizeof out, "%s/%s", scratch, function);
    long estimate = -1;
    double rise = -1;
    if (strcmp(function, "mt_capture_open") == 0) {
        mt_capture *capture = NULL;
        mt_set_max_memory_mib(1);
        estimate = needed(mt_capture_open(capture_dir, &capture));
        mt_set_max_memory_mib(0);
        start();
        check(mt_capture_open(capture_dir, &capture), function);
        rise = peak();
        mt_capture_free(capture);
    } else if (strcmp(function, "mt_texture_open") == 0) {
        mt_texture *texture = NULL;
        mt_set_max_memory_mib(1);
        estimate = needed(mt_texture_open(texture_dir, &texture));
        mt_set_max_memory_mib(0);
        start();
        check(mt_texture_open(texture_dir, &texture), function);
        rise = peak();
        mt_texture_free(texture);
    } else if (strcmp(function, "mt_reconstruct") == 0 || strcmp(function, "mt_write_outputs") == 0) {
        mt_capture *capture = NULL;
        check(mt_capture_open(capture_dir, &capture), "mt_capture_open");
        mt_reconstruct_options options = mt_reconstruct_options_default();
        mt_reconstruction *reconstruction = NULL;
        if (strcmp(function, "mt_reconstruct") == 0) {
            options.max_memory_mib = 1;
            estimate = needed(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction));
            options.max_memory_mib = 0;
            start();
            check(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), function);
            rise = peak();
        } else {
            check(mt_reconstruct(capture, &options, NULL, NULL, NULL, &reconstruction), "mt_reconstruct");
            mt_export_options export = mt_export_options_default();
            export.max_memory_mib = 1;
            estimate = needed(mt_write_outputs(reconstruction, out, &export));
            export.max_memory_mib = 0;
            start();
            check(mt_write_outputs(reconstruction, out, &export), function);
            rise = peak();
        }
        mt_reconstruction_free(reconstruction);
        mt_capture_free(capture);
    } else {
        mt_texture *texture = NULL;
        check(mt_texture_open(texture_dir, &texture), "mt_texture_open");
        mt_texture *made = NULL;
        mt_status status;
        if (strcmp(function, "mt_texture_write") == 0) {
            mt_export_options export = mt_export_options_default();
            export.max_memory_mib = 1;
            estimate = needed(mt_texture_write(texture, out, &export));
            export.max_memory_mib = 0;
            start();
            status = mt_texture_write(texture, out, &export);
        } else if (strcmp(function, "mt_analyze") == 0) {
            mt_analysis_options options = mt_analysis_options_default();
            mt_analysis analysis;
            options.max_memory_mib = 1;
            estimate = needed(mt_analyze(texture, &options, &analysis));
            options.max_memory_mib = 0;
            start();
            status = mt_analyze(texture, &options, &analysis);
        } else if (strcmp(function, "mt_remix_tile") == 0) {
            mt_tile_options options = mt_tile_options_default();
            mt_tile_periods periods;
            options.max_memory_mib = 1;
            estimate = needed(mt_remix_tile(texture, &options, &made, &periods));
            options.max_memory_mib = 0;
            start();
            status = mt_remix_tile(texture, &options, &made, &periods);
        } else if (strncmp(function, "mt_remix_grow", 13) == 0) {
            mt_texture_info info;
            check(mt_texture_get_info(texture, &info), "mt_texture_get_info");
            mt_grow_options options = mt_grow_options_default();
            options.width_mm = (double)info.width * info.pixel_size_mm;
            options.height_mm = (double)info.height * info.pixel_size_mm;
            options.method = strstr(function, "quilting")     ? MT_GROW_METHOD_QUILTING
                             : strstr(function, "by_example") ? MT_GROW_METHOD_BY_EXAMPLE
                                                              : MT_GROW_METHOD_RANDOM_PHASE;
            options.max_memory_mib = 1;
            estimate = needed(mt_remix_grow(texture, &options, &made));
            options.max_memory_mib = 0;
            start();
            status = mt_remix_grow(texture, &options, &made);
        } else if (strcmp(function, "mt_remix_blend") == 0) {
            mt_blend_options options = mt_blend_options_default();
            options.t = 0.5;
            options.max_memory_mib = 1;
            estimate = needed(mt_remix_blend(texture, texture, &options, &made, NULL));
            options.max_memory_mib = 0;
            start();
            status = mt_remix_blend(texture, texture, &options, &made, NULL);
        } else if (strcmp(function, "mt_remix_match") == 0) {
            mt_match_targets targets = mt_match_targets_default();
            targets.sq_um = 3.0;
            targets.max_memory_mib = 1;
            estimate = needed(mt_remix_match(texture, &targets, &made));
            targets.max_memory_mib = 0;
            start();
            status = mt_remix_match(texture, &targets, &made);
        } else if (strcmp(function, "mt_print_solid") == 0) {
            mt_print_options options = mt_print_options_default();
            mt_solid *solid = NULL;
            options.max_memory_mib = 1;
            estimate = needed(mt_print_solid(texture, &options, NULL, NULL, NULL, &solid));
            options.max_memory_mib = 0;
            start();
            status = mt_print_solid(texture, &options, NULL, NULL, NULL, &solid);
            mt_solid_free(solid);
        } else if (strcmp(function, "mt_mesh_build") == 0) {
            mt_mesh_options options = mt_mesh_options_default();
            mt_mesh *mesh = NULL;
            options.max_error_um = 1.0;
            options.max_memory_mib = 1;
            estimate = needed(mt_mesh_build(texture, &options, &mesh));
            options.max_memory_mib = 0;
            start();
            status = mt_mesh_build(texture, &options, &mesh);
            mt_mesh_free(mesh);
        } else if (strcmp(function, "mt_displace") == 0) {
            static const double xyz[] = {0, 0, 0, 9, 0, 0, 9, 9, 0, 0, 9, 0,
                                         0, 0, 9, 9, 0, 9, 9, 9, 9, 0, 9, 9};
            static const uint32_t triangles[] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                                 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
            mt_design design = {xyz, 8, triangles, 12, NULL};
            mt_displace_options options = mt_displace_options_default();
            options.mapping = MT_MAPPING_BOX;
            options.tile_width_mm = 5.0;
            mt_mesh *mesh = NULL;
            mt_displace_report report;
            options.max_memory_mib = 1;
            estimate = needed(mt_displace(texture, &design, &options, NULL, NULL, NULL, &mesh, &report));
            options.max_memory_mib = 0;
            start();
            status = mt_displace(texture, &design, &options, NULL, NULL, NULL, &mesh, &report);
            mt_mesh_free(mesh);
        } else if (strcmp(function, "mt_library_add") == 0 || strcmp(function, "mt_library_search_folder") == 0) {
            char db[4200];
            snprintf(db, sizeof db, "%s.mtlib", out);
            remove(db);
            mt_library *library = NULL;
            check(mt_library_create(db, &library), "mt_library_create");
            mt_library_entry entry = {NULL, "bench", NULL, 0, NULL, NULL, NULL};
            mt_library_added added;
            if (strcmp(function, "mt_library_add") == 0) {
                mt_set_max_memory_mib(1);
                estimate = needed(mt_library_add(library, texture_dir, &entry, &added));
                mt_set_max_memory_mib(0);
                start();
                status = mt_library_add(library, texture_dir, &entry, &added);
            } else {
                check(mt_library_add(library, texture_dir, &entry, &added), "mt_library_add");
                mt_search_options options = mt_search_options_default();
                mt_library_matches *matches = NULL;
                options.max_memory_mib = 1;
                estimate = needed(mt_library_search_folder(library, texture_dir, &options, &matches));
                options.max_memory_mib = 0;
                start();
                status = mt_library_search_folder(library, texture_dir, &options, &matches);
                mt_library_matches_free(matches);
            }
            mt_library_free(library);
        } else {
            fprintf(stderr, "unknown function %s\n", function);
            return 2;
        }
        rise = peak();
        check(status, function);
        mt_texture_free(made);
        mt_texture_free(texture);
    }
    printf("%s %ld %.1f\n", function, estimate, rise);
    return 0;
}
