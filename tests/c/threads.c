/* Two threads reconstruct one capture at the same time (const calls on a shared handle) and
 * keep their own last-error messages; both heights must be identical.
 *
 * usage: threads CAPTURE_DIR */
#include <pthread.h>
#include <string.h>

#include "common.h"

struct job {
    const mt_capture *capture;
    float *height;
    size_t pixels;
    int own_error_kept;
};

static void *run(void *argument) {
    struct job *job = argument;
    /* A failure on this thread must not be seen, or overwritten, by the other. */
    mt_capture *never = NULL;
    mt_capture_open(NULL, &never);
    mt_reconstruct_options options = mt_reconstruct_options_default();
    mt_reconstruction *reconstruction = NULL;
    mt_texture_info info;
    char message[64];
    job->own_error_kept = mt_last_error(message, sizeof message) == MT_STATUS_OK &&
                          strcmp(message, "`folder` is NULL") == 0;
    CHECK(mt_reconstruct(job->capture, &options, NULL, NULL, NULL, &reconstruction));
    const mt_texture *texture = mt_reconstruction_texture(reconstruction);
    CHECK(mt_texture_get_info(texture, &info));
    job->pixels = info.width * info.height;
    job->height = checked_malloc(job->pixels * sizeof(float));
    CHECK(mt_texture_copy_height_mm(texture, job->height, job->pixels));
    mt_reconstruction_free(reconstruction);
    return NULL;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s CAPTURE_DIR\n", argv[0]);
        return 2;
    }
    mt_capture *capture = NULL;
    CHECK(mt_capture_open(argv[1], &capture));
    struct job jobs[2] = {{capture, NULL, 0, 0}, {capture, NULL, 0, 0}};
    pthread_t threads[2];
    for (int i = 0; i < 2; ++i) {
        if (pthread_create(&threads[i], NULL, run, &jobs[i]) != 0) {
            fprintf(stderr, "pthread_create failed\n");
            return 2;
        }
    }
    for (int i = 0; i < 2; ++i) {
        pthread_join(threads[i], NULL);
    }
    mt_capture_free(capture);
    int same = jobs[0].pixels == jobs[1].pixels &&
               memcmp(jobs[0].height, jobs[1].height, jobs[0].pixels * sizeof(float)) == 0;
    printf("threads: %zu pixels, identical %d, own errors kept %d %d\n", jobs[0].pixels, same,
           jobs[0].own_error_kept, jobs[1].own_error_kept);
    free(jobs[0].height);
    free(jobs[1].height);
    return same && jobs[0].own_error_kept && jobs[1].own_error_kept ? 0 : 1;
}
