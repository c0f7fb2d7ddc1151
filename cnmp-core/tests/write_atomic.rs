//! `write_atomic`: what each kind of output path becomes.

use std::path::Path;

use cnmp_core::{check_writable, write_atomic, Error};

fn is_not_writable(r: cnmp_core::Result<()>) -> bool {
    matches!(r, Err(Error::NotWritable { .. }))
}

#[test]
fn regular_and_missing_files_are_replaced_keeping_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("out.csv");
    write_atomic(&p, b"one").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"one");
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
    write_atomic(&p, b"two").unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), b"two");
    let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o640);
    // Only the output is left in the folder.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn symlinks_are_followed_and_their_target_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("real")).unwrap();
    let target = d.join("real/model.cnmp");
    std::fs::write(&target, b"old").unwrap();
    // absolute, relative, a chain of two, and a dangling link
    std::os::unix::fs::symlink(&target, d.join("abs")).unwrap();
    std::os::unix::fs::symlink("real/model.cnmp", d.join("rel")).unwrap();
    std::os::unix::fs::symlink("rel", d.join("chain")).unwrap();
    std::os::unix::fs::symlink("real/new.cnmp", d.join("dangling")).unwrap();
    for (link, text) in [("abs", "a"), ("rel", "b"), ("chain", "c")] {
        write_atomic(&d.join(link), text.as_bytes()).unwrap();
        assert!(std::fs::symlink_metadata(d.join(link))
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), text);
    }
    write_atomic(&d.join("dangling"), b"d").unwrap();
    assert_eq!(std::fs::read(d.join("real/new.cnmp")).unwrap(), b"d");
    // A loop of links is refused.
    std::os::unix::fs::symlink("loop2", d.join("loop1")).unwrap();
    std::os::unix::fs::symlink("loop1", d.join("loop2")).unwrap();
    assert!(is_not_writable(write_atomic(&d.join("loop1"), b"x")));
    // No temporary file left anywhere.
    for sub in [d.to_path_buf(), d.join("real")] {
        for e in std::fs::read_dir(sub).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".tmp"), "{name}");
        }
    }
}

#[test]
fn devices_fifos_and_sockets_are_written_through() {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    // a character device
    write_atomic(Path::new("/dev/null"), b"nothing").unwrap();
    check_writable(Path::new("/dev/null")).unwrap();
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());

    let dir = tempfile::tempdir().unwrap();
    // a FIFO, read by a thread
    let fifo = dir.path().join("pipe");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "mkfifo (coreutils) could not make a FIFO");
    let f2 = fifo.clone();
    let reader = std::thread::spawn(move || std::fs::read(f2).unwrap());
    write_atomic(&fifo, b"through the pipe").unwrap();
    assert_eq!(reader.join().unwrap(), b"through the pipe");
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    // a Unix socket
    let sock = dir.path().join("sock");
    let listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
    let server = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut v = Vec::new();
        s.read_to_end(&mut v).unwrap();
        v
    });
    write_atomic(&sock, b"to the socket").unwrap();
    assert_eq!(server.join().unwrap(), b"to the socket");
    assert!(std::fs::symlink_metadata(&sock)
        .unwrap()
        .file_type()
        .is_socket());
}

#[test]
fn folders_and_missing_folders_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink(d, d.join("link-to-dir")).unwrap();
    for p in [
        d.to_path_buf(),
        d.join("."),
        d.join(".."),
        d.join("link-to-dir"),
        d.join("missing/out.csv"),
        Path::new("/").to_path_buf(),
        Path::new(".").to_path_buf(),
        Path::new("..").to_path_buf(),
    ] {
        assert!(is_not_writable(write_atomic(&p, b"x")), "{}", p.display());
        assert!(is_not_writable(check_writable(&p)), "{}", p.display());
    }
    // A file used as a folder.
    std::fs::write(d.join("file"), b"").unwrap();
    assert!(is_not_writable(write_atomic(&d.join("file/out"), b"x")));
    // Nothing was written into the folders.
    let names: Vec<_> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn stale_temporary_files_of_dead_processes_are_removed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // PIDs above the kernel's limit (4194304) never run; PID 1 always does.
    let dead = [".out.cnmp.tmp999999991", ".out.cnmp.tmp999999992.probe"];
    let kept = [
        ".out.cnmp.tmp1",
        ".other.cnmp.tmp999999991",
        ".out.cnmp.tmpx",
        "out.cnmp.tmp999999991",
    ];
    for n in dead.iter().chain(&kept) {
        std::fs::write(d.join(n), b"partial").unwrap();
    }
    write_atomic(&d.join("out.cnmp"), b"model").unwrap();
    for n in dead {
        assert!(!d.join(n).exists(), "{n} should be gone");
    }
    for n in kept {
        assert!(d.join(n).exists(), "{n} should stay");
    }
    // Our own PID's leftover is replaced, and a symlink there is not followed.
    let victim = d.join("victim");
    std::fs::write(&victim, b"keep me").unwrap();
    let own = d.join(format!(".out.cnmp.tmp{}", std::process::id()));
    std::os::unix::fs::symlink(&victim, &own).unwrap();
    write_atomic(&d.join("out.cnmp"), b"model 2").unwrap();
    assert_eq!(std::fs::read(&victim).unwrap(), b"keep me");
    assert_eq!(std::fs::read(d.join("out.cnmp")).unwrap(), b"model 2");
    assert!(std::fs::symlink_metadata(&own).is_err());
}

#[test]
#[cfg_attr(
    running_as_root,
    ignore = "root writes anyway: .ci/run runs this as an unprivileged user"
)]
fn unprivileged_a_read_only_folder_is_refused_before_and_fails_while_writing() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    let p = ro.join("out.csv");
    // Root writes anyway; the case only means something for other users.
    assert!(
        std::fs::write(ro.join("probe"), b"").is_err(),
        "this user may write into a read-only folder (root?): run as an unprivileged user"
    );
    // Found before the work: bad input; found while writing: a failure.
    assert!(matches!(check_writable(&p), Err(Error::NotWritable { .. })));
    assert!(matches!(write_atomic(&p, b"x"), Err(Error::Write { .. })));
    assert_eq!(std::fs::read_dir(&ro).unwrap().count(), 0);
}

/// A file the user made read-only is not replaced through the atomic
/// rename (which needs only the folder's permission), by root either;
/// `out/` names a folder even where nothing exists; two outputs that are
/// one file are refused, naming both.
#[test]
#[cfg(unix)]
fn read_only_files_trailing_slashes_and_one_file_twice_are_refused() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("model.cnmp");
    std::fs::write(&ro, b"keep").unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o444)).unwrap();
    for e in [check_writable(&ro), write_atomic(&ro, b"new")] {
        assert!(
            matches!(&e, Err(Error::NotWritable { reason, .. }) if reason.contains("read-only")),
            "{e:?}"
        );
    }
    assert_eq!(std::fs::read(&ro).unwrap(), b"keep");
    let slash = dir.path().join("nosuchdir/");
    let slash = Path::new(slash.to_str().unwrap());
    assert!(slash.to_str().unwrap().ends_with('/'));
    assert!(is_not_writable(check_writable(slash)));
    assert!(is_not_writable(check_writable(Path::new("nosuchdir/"))));
    let a = dir.path().join("a.cnmp");
    let b = dir.path().join(".").join("a.cnmp");
    assert!(cnmp_core::same_file(&a, &b), "not yet existing, same name");
    std::fs::write(&a, b"x").unwrap();
    let link = dir.path().join("link.cnmp");
    std::os::unix::fs::symlink(&a, &link).unwrap();
    assert!(cnmp_core::same_file(&a, &link));
    assert!(!cnmp_core::same_file(&a, &ro));
    let e = cnmp_core::check_distinct(&[("out", &a), ("checkpoint", &link)]).unwrap_err();
    assert!(
        e.to_string()
            .contains("out and checkpoint name the same file"),
        "{e}"
    );
    cnmp_core::check_distinct(&[("out", &a), ("checkpoint", &ro)]).unwrap();
}
