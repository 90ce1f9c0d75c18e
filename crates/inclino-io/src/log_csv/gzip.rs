//! Gzip recognised by its magic bytes, and a compressed log cut short read to where it ends.
use super::*;

/// Wrap a buffered stream in a gzip decoder when it starts with the gzip magic bytes. A stream
/// that ends early (a log cut by a power cut or a killed writer: everything up to its last
/// flush decodes) or is damaged ends there instead of failing, and sets `cut`.
pub fn decompress_if_gz<R: BufRead + Send + 'static>(
    mut inner: R,
    cut: Arc<AtomicBool>,
) -> std::io::Result<Box<dyn BufRead + Send>> {
    let buf = inner.fill_buf()?;
    if buf.len() >= 2 && buf[0] == 0x1f && buf[1] == 0x8b {
        Ok(Box::new(BufReader::with_capacity(
            1 << 16,
            CutTolerant {
                inner: flate2::bufread::MultiGzDecoder::new(inner),
                cut,
            },
        )))
    } else {
        Ok(Box::new(inner))
    }
}

/// A gzip decoder whose stream may end early: the end of what decodes is the end of the input.
pub(super) struct CutTolerant<R> {
    pub(super) inner: flate2::bufread::MultiGzDecoder<R>,
    pub(super) cut: Arc<AtomicBool>,
}

impl<R: BufRead> std::io::Read for CutTolerant<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if self.cut.load(Ordering::Relaxed) {
            return Ok(0);
        }
        match self.inner.read(buf) {
            Err(e) if e.kind() != std::io::ErrorKind::Interrupted => {
                self.cut.store(true, Ordering::Relaxed);
                Ok(0)
            }
            other => other,
        }
    }
}
