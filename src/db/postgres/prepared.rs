//! A connection that prepares each statement once: a statement sent as text is parsed and planned
//! anew on every call, in a round trip of its own before the one that runs it, and on a server a
//! round trip is most of what a small read costs. Named prepared statements live as long as the
//! connection, whatever becomes of the transaction they were prepared in.
//!
//! A connection the server closed (restarted, or an administrator ended it) is opened again: a read
//! that finds it closed is sent again once on the new one, and a write begins on a new one. A write
//! whose connection went in the middle is not sent again: whether its COMMIT arrived is not known,
//! so it fails, and the user decides.

use std::collections::HashMap;

use ::postgres::types::ToSql;
use ::postgres::{Client, Error, Row, Statement, Transaction};

type Params<'p> = &'p [&'p (dyn ToSql + Sync)];

pub struct Prepared {
    client: Client,
    url: String,
    statements: HashMap<String, Statement>,
}

/// How long a connection may take to be made where the URL does not say (`connect_timeout`): a
/// server's host that has gone answers nothing, and the operating system would wait minutes.
const CONNECT_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// A connection to `url`, given up after [`CONNECT_TIMEOUT`] unless the URL says otherwise.
pub fn connect(url: &str) -> Result<Client, Error> {
    let mut config: ::postgres::Config = url.parse()?;
    if config.get_connect_timeout().is_none() {
        config.connect_timeout(CONNECT_TIMEOUT);
    }
    config.connect(::postgres::NoTls)
}

/// A transaction on a [`Prepared`] connection, preparing through the same cache.
pub struct PreparedTx<'a> {
    tx: Transaction<'a>,
    statements: &'a mut HashMap<String, Statement>,
}

fn statement(
    statements: &mut HashMap<String, Statement>,
    prepare: impl FnOnce(&str) -> Result<Statement, Error>,
    sql: &str,
) -> Result<Statement, Error> {
    if let Some(s) = statements.get(sql) {
        return Ok(s.clone());
    }
    let s = prepare(sql)?;
    statements.insert(sql.to_string(), s.clone());
    Ok(s)
}

/// The reads both give, each on a statement prepared once; `$again` is what to do when a read
/// fails: try once more where the connection can be opened anew.
macro_rules! prepared_calls {
    ($client:ident, $again:ident) => {
        pub fn query(&mut self, sql: &str, params: Params) -> Result<Vec<Row>, Error> {
            $again!(self, {
                let s = statement(&mut self.statements, |q| self.$client.prepare(q), sql)?;
                self.$client.query(&s, params)
            })
        }

        // Not every one reads exactly one row (a write's transaction does not, now).
        #[allow(dead_code)]
        pub fn query_one(&mut self, sql: &str, params: Params) -> Result<Row, Error> {
            $again!(self, {
                let s = statement(&mut self.statements, |q| self.$client.prepare(q), sql)?;
                self.$client.query_one(&s, params)
            })
        }

        pub fn query_opt(&mut self, sql: &str, params: Params) -> Result<Option<Row>, Error> {
            $again!(self, {
                let s = statement(&mut self.statements, |q| self.$client.prepare(q), sql)?;
                self.$client.query_opt(&s, params)
            })
        }
    };
}

/// Inside a transaction: once, whatever happens (a transaction cannot move to a new connection).
macro_rules! once {
    ($self:ident, $call:block) => {
        (|| $call)()
    };
}

/// On the connection: again on a new one, where the server closed this one.
macro_rules! reopened {
    ($self:ident, $call:block) => {{
        $self.revive()?;
        let first = (|| $call)();
        match first {
            Err(_) if $self.client.is_closed() => {
                $self.revive()?;
                (|| $call)()
            }
            done => done,
        }
    }};
}

impl<'a> PreparedTx<'a> {
    prepared_calls!(tx, once);

    pub fn execute(&mut self, sql: &str, params: Params) -> Result<u64, Error> {
        let s = statement(self.statements, |q| self.tx.prepare(q), sql)?;
        self.tx.execute(&s, params)
    }

    pub fn commit(self) -> Result<(), Error> {
        self.tx.commit()
    }

    /// The transaction itself, for what prepares nothing (a copy's bulk statements).
    pub fn into_inner(self) -> Transaction<'a> {
        self.tx
    }
}

impl Prepared {
    /// `client`, connected to `url` (where it connects again).
    pub fn new(client: Client, url: &str) -> Prepared {
        Prepared { client, url: url.to_string(), statements: HashMap::new() }
    }

    /// A new connection where the server closed this one; its statements are prepared anew.
    fn revive(&mut self) -> Result<(), Error> {
        if self.client.is_closed() {
            self.client = connect(&self.url)?;
            self.statements.clear();
        }
        Ok(())
    }

    prepared_calls!(client, reopened);

    pub fn transaction(&mut self) -> Result<PreparedTx<'_>, Error> {
        self.revive()?;
        Ok(PreparedTx { tx: self.client.transaction()?, statements: &mut self.statements })
    }

    /// The connection as the `postgres` crate gives it (a transaction of a chosen isolation).
    pub fn client(&mut self) -> Result<&mut Client, Error> {
        self.revive()?;
        Ok(&mut self.client)
    }
}
