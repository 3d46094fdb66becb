/* Standard streams for the RISC-V C firmware (picolibc), done as newlib's librdimon does them on
 * the Cortex-M4F: stdin, stdout and stderr are the semihosting files ":tt" opened for reading,
 * writing and appending, which QEMU (target=native) maps to its own stdin, stdout and stderr.
 * picolibc's libsemihost streams write every character with SYS_WRITEC, which QEMU 7.2 sends to
 * its semihosting console, i.e. its stderr: the trace would not be on stdout. Defining the
 * three streams here keeps libsemihost's (iob.c) out of the link; the rest of libsemihost
 * (SYS_EXIT_EXTENDED for exit, the system calls used here) is picolibc's.
 *
 * stdout is line-buffered (one SYS_WRITE per line rather than per character) and flushed by
 * fflush and at exit; stderr is unbuffered. host.c calls initialise_monitor_handles() first, as
 * librdimon asks; the files are also opened on first use. */
#include <semihost.h>
#include <stdio.h>
#include <stdlib.h>

static int fd_in = -1, fd_out = -1, fd_err = -1;
static char out_buf[256];
static size_t out_len;

static int open_tt(int *fd, int mode) {
    if (*fd < 0) *fd = sys_semihost_open(":tt", mode);
    return *fd;
}

/* SYS_WRITE returns the number of bytes it did not write. */
static int out_flush(FILE *f) {
    (void)f;
    size_t n = out_len;
    out_len = 0;
    if (n == 0) return 0;
    if (open_tt(&fd_out, SH_OPEN_W) < 0) return EOF;
    return sys_semihost_write(fd_out, out_buf, n) == 0 ? 0 : EOF;
}

static int out_put(char c, FILE *f) {
    out_buf[out_len++] = c;
    if ((c == '\n' || out_len == sizeof out_buf) && out_flush(f) != 0) return EOF;
    return (unsigned char)c;
}

static int err_put(char c, FILE *f) {
    (void)f;
    if (open_tt(&fd_err, SH_OPEN_A) < 0 || sys_semihost_write(fd_err, &c, 1) != 0) return EOF;
    return (unsigned char)c;
}

/* SYS_READ returns the number of bytes it did not read: 1 is the end of the input. */
static int in_get(FILE *f) {
    (void)f;
    unsigned char c;
    if (open_tt(&fd_in, SH_OPEN_R) < 0 || sys_semihost_read(fd_in, &c, 1) != 0) return EOF;
    return c;
}

static FILE in_file = FDEV_SETUP_STREAM(NULL, in_get, NULL, _FDEV_SETUP_READ);
static FILE out_file = FDEV_SETUP_STREAM(out_put, NULL, out_flush, _FDEV_SETUP_WRITE);
static FILE err_file = FDEV_SETUP_STREAM(err_put, NULL, NULL, _FDEV_SETUP_WRITE);
FILE *const stdin = &in_file;
FILE *const stdout = &out_file;
FILE *const stderr = &err_file;

static void flush_at_exit(void) { out_flush(stdout); }

void initialise_monitor_handles(void);
void initialise_monitor_handles(void) {
    open_tt(&fd_in, SH_OPEN_R);
    open_tt(&fd_out, SH_OPEN_W);
    open_tt(&fd_err, SH_OPEN_A);
    atexit(flush_at_exit);
}
