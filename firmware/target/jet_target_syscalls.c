/*
 * jet_target_syscalls.c - the newlib system-call hooks for the bare-metal
 * target, on top of jetshape's own semihosting (jet_semihost.c).
 *
 * newlib's stdio (printf, putchar, fflush) ends in _write; exit() ends in
 * _exit; malloc (stdio allocates its buffers) in _sbrk. Defining them here
 * instead of linking librdimon (--specs=rdimon.specs) keeps the exit status
 * exact (SYS_EXIT_EXTENDED, see jet_semihost_exit) and lets our own reset
 * handler be the only startup code. stdout and stderr go to the semihosting
 * console; there is no input and no file system (the on-target tests get
 * their data compiled in).
 *
 * Written for jetshape; not derived from libgloss or any vendor sample.
 */
#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/stat.h>
#include <sys/types.h>

#include "jet_semihost.h"

/* The heap lies between these linker-script symbols (mps2_an386.ld). */
extern char jet_ld_heap_start[];
extern char jet_ld_heap_end[];

/* Declared here: newlib declares them only for its own use. */
int _write(int fd, const char *buf, int len);
int _read(int fd, char *buf, int len);
int _close(int fd);
int _fstat(int fd, struct stat *st);
int _isatty(int fd);
off_t _lseek(int fd, off_t offset, int whence);
void *_sbrk(ptrdiff_t increment);
void _exit(int status);
int _kill(int pid, int sig);
int _getpid(void);
void _init(void);
void _fini(void);

static int jet_syscalls_is_console(int fd)
{
    return fd == 1 || fd == 2;
}

int _write(int fd, const char *buf, int len)
{
    if (!jet_syscalls_is_console(fd) || len < 0) {
        errno = EBADF;
        return -1;
    }
    jet_semihost_write(buf, (size_t)len);
    return len;
}

int _read(int fd, char *buf, int len)
{
    (void)fd;
    (void)buf;
    (void)len;
    return 0; /* end of input */
}

int _close(int fd)
{
    (void)fd;
    errno = EBADF;
    return -1;
}

int _fstat(int fd, struct stat *st)
{
    if (!jet_syscalls_is_console(fd) && fd != 0) {
        errno = EBADF;
        return -1;
    }
    st->st_mode = S_IFCHR; /* a terminal: stdout is then line-buffered */
    return 0;
}

int _isatty(int fd)
{
    return (fd >= 0 && fd <= 2) ? 1 : 0;
}

off_t _lseek(int fd, off_t offset, int whence)
{
    (void)fd;
    (void)offset;
    (void)whence;
    errno = ESPIPE;
    return (off_t)-1;
}

void *_sbrk(ptrdiff_t increment)
{
    static char *heap_top = jet_ld_heap_start;
    char *old = heap_top;

    if (increment < 0 ? (jet_ld_heap_start - heap_top > increment)
                      : (jet_ld_heap_end - heap_top < increment)) {
        errno = ENOMEM;
        return (void *)-1;
    }
    heap_top += increment;
    return old;
}

void _exit(int status)
{
    jet_semihost_exit(status);
}

int _kill(int pid, int sig)
{
    (void)pid;
    /* abort() raises SIGABRT: end the program with a failure status. */
    jet_semihost_exit(128 + sig);
}

int _getpid(void)
{
    return 1;
}

/* Normally from crti.o/crtn.o, which -nostartfiles leaves out: the hooks
 * __libc_init_array and __libc_fini_array call around the init/fini arrays. */
void _init(void)
{
}

void _fini(void)
{
}
